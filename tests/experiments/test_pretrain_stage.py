"""The comparison's predictor pre-training stage builds the model its config names, the free-motion rule included."""

from physlearn.config import load_config
from physlearn.config_files import resolve_config_path
from physlearn.evaluation.predictor_table import load_predictor
from physlearn.experiments.config import CompareConfig
from physlearn.experiments.pretraining import pretrain_predictor
from physlearn.models.relational import RelationalPredictor


def test_the_stage_pretrains_the_configured_relational_model(tmp_path):
    overrides = [
        f"run_dir={tmp_path}",
        "serial=true",
        "parallel_units=1",
        "pretrain.kind=relational",
        "pretrain.free_motion=always",  # not the default: the stage must pass it on
        "pretrain.train_trials=2",
        "pretrain.test_trials=1",
        "pretrain.frames_per_trial=60",
        "pretrain.epochs=1",
        "pretrain.epoch_samples=64",
        "pretrain.batch_size=32",
    ]
    config = load_config(CompareConfig, resolve_config_path("compare"), overrides)
    loaded = load_predictor(pretrain_predictor(config, excluded=[], progress=False))
    assert isinstance(loaded.model, RelationalPredictor)
    assert loaded.model.config.relational.free_motion == "always"
