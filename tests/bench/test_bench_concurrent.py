"""``physlearn bench concurrent`` measures the experiment config's own concurrent unit, and its learner alone."""

from __future__ import annotations

from pathlib import Path

import pytest

from physlearn.bench import concurrent
from physlearn.errors import InputError

#: A comparison shrunk to seconds; the RQN trains on 64 sampled transitions per action at batch 16 (4 updates).
TINY = [
    "pretrain.hidden=8",
    "active.agent.hidden=6",
    "active.agent.batch_size=16",
    "active.replay_ratio=64",
    "active.predictor.batch_size=64",
    "active.rollout.worlds_per_worker=4",
    "active.rollout.chunk_actions=8",
]


def test_settings_come_from_the_experiment_config():
    settings = concurrent.experiment_settings(None, ["active.replay_ratio=51.2"])
    assert settings.unit.method == "concurrent"
    assert settings.unit.rqn.replay_ratio == 51.2  # the override reaches the unit
    assert settings.model.kind == "relational"  # configs/compare.yaml pre-trains the relational model, not the default
    assert settings.model.relational.free_motion == "none"  # the network alone, unless the config asks for the rule
    with_rule = concurrent.experiment_settings(None, ["pretrain.free_motion=predict"], width=16)
    assert with_rule.model.relational.free_motion == "predict" and with_rule.model.relational.width == 16
    assert settings.unit.predictor.batch_size == 256
    assert settings.unit.intrinsic.kind == "loss_drop"  # the comparison's concurrent reward, not the unit default


def test_a_config_without_the_concurrent_method_is_bad_input():
    with pytest.raises(InputError, match="methods: bench concurrent measures the concurrent method"):
        concurrent.experiment_settings(None, ["methods=[random, passive]"])


def test_learner_alone_trains_at_the_configs_ratio_and_profiles_its_step(tmp_path: Path):
    settings = concurrent.experiment_settings(None, TINY)
    predictor = concurrent.fresh_predictor(tmp_path, settings.model)
    result = concurrent.learner_alone(settings, predictor, tmp_path / "alone", threads=1, seconds=0.3)
    assert result["fps"] > 0 and result["fps_per_cpu_s"] > 0
    # updates are owed per action: 64 transitions per action, give or take one update's carry per chunk
    assert result["rqn_transitions_per_action"] == pytest.approx(64, rel=0.1)
    rows = {label: (ms, share) for label, ms, share in result["profile"]}
    step_ms, step_share = rows["one learner step (ActiveTrainer.process)"]
    assert step_share == 100.0 and step_ms > 0
    parts = [label for label in rows if label.startswith(("predictor updates", "RQN updates"))]
    assert len(parts) == 2 and all(0 < rows[p][1] <= 100 for p in parts)


def test_actor_learner_is_measured_past_the_warm_up_at_the_configs_ratio(ray_session, tmp_path: Path):
    settings = concurrent.experiment_settings(None, TINY)
    predictor = concurrent.fresh_predictor(tmp_path, settings.model)
    result = concurrent.actor_learner(settings, predictor, tmp_path / "run", workers=1, threads=1, seconds=0.5)
    assert result["fps"] > 0 and 0 < result["learner_cpu"]
    # chunks before learn_start carry no updates; counting them would show fewer transitions per action
    assert result["rqn_transitions_per_action"] == pytest.approx(64, rel=0.1)


def test_the_predictor_kind_and_width_can_be_chosen(tmp_path: Path):
    """``--kind relational --width 16`` measures a relational predictor; bad kinds are bad input."""
    from physlearn.evaluation.predictor_table import load_predictor
    from physlearn.models.relational import RelationalPredictor

    settings = concurrent.experiment_settings(None, TINY, kind="relational", width=16)
    assert concurrent.experiment_settings(None, ["pretrain.kind=relational"]).model.kind == "relational"
    assert settings.model.kind == "relational" and settings.model.relational.width == 16
    predictor = concurrent.fresh_predictor(tmp_path, settings.model)
    loaded = load_predictor(predictor)
    assert isinstance(loaded.model, RelationalPredictor) and loaded.model.config.relational.width == 16
    result = concurrent.learner_alone(settings, predictor, tmp_path / "alone", threads=1, seconds=0.3)
    assert result["fps"] > 0
    with pytest.raises(InputError, match="--kind: 'lstm' is not a predictor kind"):
        concurrent.experiment_settings(None, [], kind="lstm")


def test_the_batch_one_figure_brackets_the_main_variant():
    """The ratio's denominator is the mean of the halves before and after; the drift says how far the machine moved."""
    before = {"fps": 200.0, "learner_cpu": 1.0, "fps_per_cpu_s": 200.0}
    after = {"fps": 100.0, "learner_cpu": 0.5, "fps_per_cpu_s": 200.0}
    bracketed = concurrent._bracketed(before, after)
    assert bracketed["fps"] == 150.0 and bracketed["learner_cpu"] == 0.75 and bracketed["fps_per_cpu_s"] == 200.0
    assert bracketed["drift"] == 0.5


def test_the_ceiling_overlaps_the_rqn_updates_as_the_actor_learner_does():
    assert concurrent.actor_learner_overlap(concurrent.experiment_settings(None, [])) == "always"  # auto, Ray workers
    never = concurrent.experiment_settings(None, ["active.rqn_overlap=never"])
    assert concurrent.actor_learner_overlap(never) == "never"


def test_the_ceilings_player_leaves_the_learners_threads(tmp_path: Path):
    """The ceiling's worker plays in the learner's process: building it must not cut the learner to one thread."""
    import torch

    from physlearn.training.active import ActiveTrainer

    settings = concurrent.experiment_settings(None, TINY)
    predictor = concurrent.fresh_predictor(tmp_path, settings.model)
    config = concurrent.bench_config(settings, predictor, tmp_path / "alone", 1, threads=2, serial=True)
    before = torch.get_num_threads()
    try:
        player = concurrent.Player(ActiveTrainer.from_config(config, run=None))
        assert torch.get_num_threads() == 2
        assert player.chunk().n_transitions > 0
    finally:
        torch.set_num_threads(before)
