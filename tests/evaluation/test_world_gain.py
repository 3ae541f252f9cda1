"""World-specific learning runs: parallel equals serial, rule-``predict`` rows reuse the ``none`` continuations,
and a bad checkpoint stops the run before any data is made."""

import importlib.util
from pathlib import Path

import pytest
import torch

from physlearn.config import config_to_dict
from physlearn.evaluation.predictor_table import load_predictor
from physlearn.evaluation.world_gain import WorldGainConfig, run_world_gain, training_groups
from physlearn.models.factory import CHECKPOINT_FORMAT, ModelConfig, build_predictor, checkpoint_tensors
from physlearn.models.relational import RelationalConfig
from physlearn.runs import save_checkpoint

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "world_gain.py"


def _relational(directory: Path, name: str, free_motion: str, seed: int = 0) -> str:
    """A small untrained relational predictor saved as a checkpoint; the same seed gives the same weights."""
    torch.manual_seed(seed)
    config = ModelConfig(kind="relational", relational=RelationalConfig(8, free_motion))
    meta = {"format": CHECKPOINT_FORMAT, "model": config_to_dict(config), "step": 0}
    model = build_predictor(config)
    return str(save_checkpoint(directory / name, checkpoint_tensors(model, torch.full((4,), 0.25)), meta))


@pytest.fixture(scope="module")
def checkpoints(tmp_path_factory):
    directory = tmp_path_factory.mktemp("world_gain_checkpoints")
    return {
        "none": _relational(directory, "none", "none"),
        "predict": _relational(directory, "predict", "predict"),
        "always": _relational(directory, "always", "always"),
        "other": _relational(directory, "other", "none", seed=1),
    }


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    """One output directory: the runs share their data sets (made by the first) and differ by label."""
    return tmp_path_factory.mktemp("world_gain")


def _run(out, checkpoints, label, parallel, capsys=None):
    config = WorldGainConfig(
        out=str(out),
        label=label,
        checkpoints=checkpoints,
        worlds=2,
        seeds=1,
        frames=[300],
        test_trials=1,
        test_samples=300,
        batch_size=64,
        parallel=parallel,
    )
    return run_world_gain(config)


def test_training_groups_pair_predict_with_the_same_weights_only(checkpoints):
    """``predict`` trains as ``none`` on the same weights; ``always`` trains otherwise; other weights are apart."""
    loaded = [load_predictor(checkpoints[k]) for k in ("none", "always", "predict", "other")]
    assert training_groups(loaded) == [
        (checkpoints["none"], checkpoints["predict"]),
        (checkpoints["always"],),
        (checkpoints["other"],),
    ]


def test_parallel_equals_serial_and_predict_reuses_the_none_continuation(ray_session, out, checkpoints, capsys):
    paths = [checkpoints["none"], checkpoints["predict"]]
    serial = _run(out, paths, "serial", parallel=1)
    lines = [line for line in capsys.readouterr().out.splitlines() if line.startswith("world_gain: [")]
    # One continuation a (frames, data set) for the pair: the general control and the 2 worlds', not 6.
    assert len(lines) == 3 and lines[-1].startswith("world_gain: [3/3] seed 0, ")
    assert "Relational model (free-motion rule: predict)" in lines[0]
    parallel = _run(out, paths, "parallel", parallel=2)
    assert parallel["rows"] == serial["rows"] and len(serial["rows"]) == 4
    # The predict rows as a run of the predict checkpoint alone (its own continuation) gives them...
    alone = _run(out, [checkpoints["predict"]], "predict_alone", parallel=1)
    predict_rows = [row for row in serial["rows"] if row["checkpoint"] == checkpoints["predict"]]
    assert alone["rows"] == predict_rows
    # ... and their scoring differs from the none rows' (the rule acts when predicting).
    none_rows = [row for row in serial["rows"] if row["checkpoint"] == checkpoints["none"]]
    for none_row, predict_row in zip(none_rows, predict_rows, strict=True):
        assert none_row["world"] == predict_row["world"]
        assert none_row["loss_general"] != predict_row["loss_general"]
        assert none_row["loss_before"] != predict_row["loss_before"]
    assert (out / "results_parallel.json").exists() and (out / "table_serial.md").exists()


def _script_main():
    spec = importlib.util.spec_from_file_location("world_gain_script", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.main


def test_a_missing_checkpoint_is_one_line_and_exit_2_before_any_data(tmp_path, checkpoints, capsys):
    missing = tmp_path / "nowhere" / "epoch_0050.pt"
    out = tmp_path / "out"
    code = _script_main()(["--set", f"out={out}", "--set", f"checkpoints=[{checkpoints['none']},{missing}]"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert err == [f"world_gain: error: {missing}: no such checkpoint"]
    assert not out.exists()
