"""The comparison end to end at a tiny scale: held-out worlds, units, resume, report."""

from __future__ import annotations

import json

import numpy as np
import pytest

from physlearn.config import config_from_dict, load_config
from physlearn.data.windows import WindowedSamples
from physlearn.errors import InputError
from physlearn.evaluation.cross_play import TEST_SET_COLUMN
from physlearn.experiments.comparison import compare
from physlearn.experiments.config import CompareConfig, validate
from physlearn.experiments.cross_play import column_losses, play_columns
from physlearn.experiments.pretraining import DISSERTATION_WORLDS, held_out_worlds
from physlearn.methods import METHODS
from physlearn.training.active_config import ActiveConfig
from physlearn.userfiles import read_yaml
from physlearn.world.setups import WorldSetup


def test_held_out_worlds_start_with_the_seeds_and_are_distinct_worlds_with_forces():
    worlds = held_out_worlds(10, seed=1)
    assert worlds[:2] == [list(w) for w in DISSERTATION_WORLDS]
    assert len({json.dumps(w) for w in worlds}) == 10
    assert all(WorldSetup.parse(w).has_forces for w in worlds[2:])
    assert held_out_worlds(10, seed=1) == worlds and held_out_worlds(10, seed=2) != worlds


def test_unknown_method_is_named():
    with pytest.raises(InputError) as err:
        validate(load_config(CompareConfig, None, ["methods=[random, curious]"]))
    assert err.value.field == "methods[1]"


#: Each unit's frame budget: evaluated at 0, half-way and the end, two loops of the separate method (1,500 frames,
#: as before, took 44 s against 38 s side by side; the stages' fixed costs are most of the test's time).
UNIT_FRAMES = 750


def test_tiny_comparison_writes_a_report_and_resumes_without_rerunning(ray_session, tmp_path, predictor_checkpoint):
    overrides = [
        f"run_dir={tmp_path / 'cmp'}",
        "worlds=2",
        "seeds=1",
        "parallel_units=2",
        "video_actions=10",
        f"pretrain.predictor_checkpoint={predictor_checkpoint}",
        "pretrain.catch_minutes=0.05",
        "pretrain.catch_worlds=8",
        "active.agent.hidden=22",
        f"active.frames={UNIT_FRAMES}",
        f"active.eval_every={UNIT_FRAMES // 2}",
        "active.test_trials=1",
        "active.test_samples=300",
        "active.learn_start=50",
        "active.agent.batch_size=32",
        "active.predictor.batch_size=128",
        "active.rollout.worlds_per_worker=8",
        "active.rollout.chunk_actions=4",
        "active.separate.agent_actions_per_loop=64",
        f"active.separate.frames_per_loop={UNIT_FRAMES // 2}",
        "active.knowledge.hypotheses=64",
        "infogain_intrinsic.info_gain_hypotheses=16",
        "cross_play.trials=2",
        "cross_play.frames_per_trial=100",
        "cross_play.samples=0",
    ]
    config = load_config(CompareConfig, None, overrides)
    report = compare(config, progress=False, log=lambda line: None)
    text = report.read_text()
    for method in METHODS:
        assert f"| {method} |" in text
    assert "## Verdict" in text and "## Free-flight loss" in text and "episode.mp4" in text
    assert "## Contact-window loss" in text and "## Open-loop rollout error at 120 frames (m)" in text
    assert "## Oracle: the simulator with the true setup" in text
    assert "## Behaviour" in text and "## How much the agents trained" in text and "Catch pre-training:" in text
    assert "## Knowledge" in text and "knowledge.png" in text and "## Strategies" in text
    assert "| people, force question | 900 | 2.5 |" in text and "| people, mass question | 1413 | 3.92 |" in text
    summary = json.loads((tmp_path / "cmp" / "summary.json").read_text())
    units = summary["units"]
    assert set(units) == set(METHODS) and all(len(rows) == 2 for rows in units.values())
    assert all(row["behaviour"]["frames"] >= UNIT_FRAMES for rows in units.values() for row in rows)
    assert all(row["rqn_updates"] > 0 and row["target_copies"] >= 0 for row in units["concurrent"])
    assert set(summary["knowledge"]) == {"entropy", "p_true", "force_accuracy", "mass_accuracy"}
    assert set(summary["knowledge"]["force_accuracy"]) == set(METHODS)
    assert set(summary["strategies"]) == set(summary["knowledge"]["entropy"])
    assert summary["strategies"]["passive"]["control_periods"] == 0  # the passive cursor never grabs
    curves = [json.loads(line) for line in (tmp_path / "cmp" / "curves.jsonl").read_text().splitlines()]
    assert all("contact_loss" in c and "rollout_error_m" in c and "oracle" in c for c in curves)
    assert len(curves) == 2 * len(METHODS) and {tuple(c["world"]) for c in curves} == {
        tuple(w) for w in DISSERTATION_WORLDS
    }
    assert all(c["frames"][-1] >= UNIT_FRAMES for c in curves)
    unit_dirs = sorted((tmp_path / "cmp" / "units").glob("*/*"))
    assert len(unit_dirs) == 2 * len(METHODS)
    for unit_dir in unit_dirs:  # every unit's files came back from its Ray task to the driver's run directory
        assert (unit_dir / "checkpoints" / "latest.pt").exists() and (unit_dir / "summary.json").exists()
        events = list(unit_dir.glob("events.out.tfevents*"))
        assert any(b"_hparams_/session_start_info" in path.read_bytes() for path in events)
    _check_cross_play(tmp_path / "cmp", summary["cross_play"], curves)
    assert "## Cross-play" in text and "**Cross-play, each method against random on the plays neither made" in text
    unit_curves = sorted((tmp_path / "cmp" / "units").glob("*/*/curve.json"))
    stamps = [p.stat().st_mtime_ns for p in unit_curves]
    cross = tmp_path / "cmp" / "cross_play"
    kept = sorted((cross / "plays").glob("*/*.npy")) + sorted((cross / "scores").glob("*/*.json"))
    kept_stamps = [p.stat().st_mtime_ns for p in kept]
    stopped = cross / "scores" / "catch" / "world01_seed0.json"  # as a stage stopped before this learner was scored
    scored = stopped.read_text()
    stopped.unlink()
    (cross / "done.json").unlink()
    compare(config, progress=False, log=lambda line: None)  # everything done: nothing runs again
    assert [p.stat().st_mtime_ns for p in unit_curves] == stamps
    assert [p.stat().st_mtime_ns if p != stopped else 0 for p in kept] == [  # only the missing score was made
        s if p != stopped else 0 for p, s in zip(kept, kept_stamps)
    ]
    assert stopped.read_text() == scored and (cross / "done.json").exists()
    with pytest.raises(InputError, match="cross_play.trials"):  # a finished stage made by another size is refused
        compare(load_config(CompareConfig, None, [*overrides, "cross_play.trials=3"]), progress=False, log=print)


def _check_cross_play(root, cross_play, curves) -> None:
    """A row per learner, a column per play and the test set; the cells are the learners' losses on those trials."""
    assert cross_play["learners"] == list(METHODS)
    assert cross_play["columns"] == [*play_columns(METHODS), TEST_SET_COLUMN] and "general" not in cross_play["plays"]
    final = {(c["method"], json.dumps(c["world"])): c["test_loss"][-1] for c in curves}
    for world in cross_play["per_world"]:  # one seed: each cell is one learner's loss
        for learner, cells in world["matrix"].items():
            assert cells[TEST_SET_COLUMN] == final[(learner, json.dumps(world["world"]))]
    trials = np.load(root / "cross_play" / "plays" / "random" / "world00_seed0.npy")
    assert trials.shape == (2, 100, 22)
    unit = config_from_dict(ActiveConfig, read_yaml(root / "units" / "concurrent" / "world00_seed0" / "config.yaml"))
    samples = WindowedSamples(trials)
    direct = column_losses(unit, {"random": (samples, np.arange(len(samples)))})["random"]
    (world,) = [w for w in cross_play["per_world"] if w["world"] == list(DISSERTATION_WORLDS[0])]
    assert world["matrix"]["concurrent"]["random"] == pytest.approx(direct, rel=1e-6)
