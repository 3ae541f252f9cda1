"""The four ways to feed a predictor in a new world, on the same components as the actor-learner."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from _argv import TINY_TRAIN, set_args
from under_test import subprocess_env

from physlearn.config import load_config
from physlearn.distributed.workers import RolloutWorker
from physlearn.errors import InputError
from physlearn.runs import Run, load_checkpoint, prepare_run
from physlearn.training.active import CURVE_FILE, ActiveConfig, ActiveTrainer
from physlearn.training.observers import TrainingObserver

WORLD = [0, 3, 0, 3, -3, 0, "B"]


def _config(tmp_path, predictor, method, **extra):
    overrides = [
        f"method={method}",
        f"run_dir={tmp_path / method}",
        f"predictor.checkpoint={predictor}",
        "predictor.batch_size=256",
        "predictor.lr=1e-3",
        "agent.hidden=8",
        "agent.batch_size=64",
        "frames=6000",
        "eval_every=3000",
        "test_trials=1",
        "test_samples=500",
        "learn_start=100",
        "serial=true",
        "rollout.worlds_per_worker=8",
        "rollout.chunk_actions=8",
        "checkpoint_every_s=0",
    ] + [f"{k}={v}" for k, v in extra.items()]
    return load_config(ActiveConfig, None, overrides)


@pytest.mark.parametrize("method", ["concurrent", "random", "passive"])
def test_methods_learn_on_equal_frame_budgets(tmp_path, predictor_checkpoint, method):
    config = _config(tmp_path, predictor_checkpoint, method)
    run, _ = prepare_run(config, resume=False)
    result = ActiveTrainer.from_config(config, run).train()
    curve = json.loads((tmp_path / method / CURVE_FILE).read_text())
    assert curve["method"] == method and curve["world"] == WORLD
    chunk_frames = 8 * 8 * 5  # evaluations fall on the first chunk boundary past each eval_every
    assert curve["frames"][0] == 0 and 3000 <= curve["frames"][1] < 3000 + chunk_frames and curve["frames"][-1] >= 6000
    assert result.progress.frames >= 6000 and result.progress.agent_frames == 0
    assert curve["test_loss"][-1] < curve["test_loss"][0]  # an untrained predictor improves on any play
    assert (result.counters.updates > 0) == (method == "concurrent")  # only the curious agent's RQN learns
    # the flat record a unit's summary.json holds: every counter, the measures and the agent's counts as keys
    flat = result.to_dict()
    assert flat["frames"] == result.progress.frames and flat["chunks"] == result.counters.chunks
    assert flat["final_test_loss"] == curve["test_loss"][-1] and flat["rqn_updates"] == result.agent.rqn_updates
    metrics = Run(tmp_path / method, tensorboard=False).read_metrics()
    assert any("predictor/test_loss" in m for m in metrics) and any("perf/env_frames_per_s" in m for m in metrics)


def test_concurrent_rewards_include_the_loss_drop(tmp_path, predictor_checkpoint):
    config = _config(tmp_path, predictor_checkpoint, "concurrent", frames=2000)
    seen = []

    class Rewards(TrainingObserver):
        def on_rewards(self, trainer, phase, chunk, intrinsic):
            seen.append(intrinsic[chunk.transition])

    ActiveTrainer.from_config(config, run=None, observers=[Rewards()]).train()
    intrinsic = np.concatenate(seen)
    assert intrinsic.mean() > 0  # training on a frame lowers its loss, on average
    assert np.abs(intrinsic).max() > 0


def test_passive_play_never_moves_the_cursor_or_holds(tmp_path, predictor_checkpoint):
    config = _config(tmp_path, predictor_checkpoint, "passive", frames=1000)
    trainer = ActiveTrainer.from_config(config, run=None)
    chunk = RolloutWorker(0, trainer.worker_spec).sample(4, 0.0)
    assert (chunk.actions == 0).all()
    assert (chunk.frames[..., 0] == 3.0).all() and (chunk.frames[..., 1] == 2.0).all()
    assert (chunk.frames[..., 2:6] == 0).all()


def test_separate_framework_alternates_agent_training_and_recording(tmp_path, predictor_checkpoint):
    config = _config(
        tmp_path,
        predictor_checkpoint,
        "separate",
        **{"intrinsic.kind": "loss", "separate.agent_actions_per_loop": 200, "separate.frames_per_loop": 2000},
    )
    run, _ = prepare_run(config, resume=False)
    result = ActiveTrainer.from_config(config, run).train()
    assert result.progress.frames >= 6000
    assert (
        result.progress.agent_frames >= 3 * 200 * 5
    )  # three loops trained the agent on frames the predictor did not learn from
    assert result.progress.loops >= 2 and result.counters.updates > 0


def test_separate_framework_rewards_the_loss_and_refuses_the_loss_drop(tmp_path, predictor_checkpoint):
    def trainer(method, **extra):
        return ActiveTrainer.from_config(_config(tmp_path, predictor_checkpoint, method, **extra), run=None)

    assert trainer("separate").intrinsic.kind == "loss"  # auto
    assert trainer("concurrent").intrinsic.kind == "loss_drop"
    with pytest.raises(InputError) as err:
        trainer("separate", **{"intrinsic.kind": "loss_drop"})
    assert err.value.field == "intrinsic.kind"


def _train_command(tmp_path, predictor, *extra):
    settings = [f"run_dir={tmp_path / 'run'}", f"predictor.checkpoint={predictor}", *TINY_TRAIN]
    settings += ["learn_start=100", "agent.batch_size=32"]
    command = [sys.executable, "-m", "physlearn", "train", "concurrent", "--serial", "--no-progress"]
    return [*command, *set_args(settings), *extra]


def test_sigterm_writes_a_last_checkpoint_and_resume_continues_the_counters(tmp_path, predictor_checkpoint):
    proc = subprocess.Popen(
        _train_command(tmp_path, predictor_checkpoint, "--set", "frames=100000000", "--set", "checkpoint_every_s=0"),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=subprocess_env(),
    )
    curve_path = tmp_path / "run" / CURVE_FILE
    deadline = time.time() + 90
    while time.time() < deadline and not (
        curve_path.exists() and len(json.loads(curve_path.read_text())["frames"]) >= 2
    ):
        time.sleep(0.2)
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    stopped = json.loads(out.strip().splitlines()[-1])
    assert stopped["reason"] == "stopped"
    _, meta = load_checkpoint(tmp_path / "run" / "checkpoints" / "latest.pt")
    assert meta["counters"]["frames"] == stopped["frames"] > 0
    target = stopped["frames"] + 3000
    resumed = subprocess.run(
        _train_command(tmp_path, predictor_checkpoint, "--set", f"frames={target}", "--resume"),
        capture_output=True,
        text=True,
        timeout=120,
        env=subprocess_env(),
    )
    assert resumed.returncode == 0, resumed.stderr
    final = json.loads(resumed.stdout.strip().splitlines()[-1])
    assert final["frames"] >= target and final["chunks"] > stopped["chunks"]
    curve = json.loads(curve_path.read_text())
    assert (
        curve["frames"][: len(meta["curve"]["frames"])] == meta["curve"]["frames"]
    )  # the old curve is kept and extended
    assert curve["frames"] == sorted(curve["frames"])


def test_a_killed_run_resumes_from_its_last_checkpoint(tmp_path, predictor_checkpoint):
    proc = subprocess.Popen(
        _train_command(tmp_path, predictor_checkpoint, "--set", "frames=100000000", "--set", "checkpoint_every_s=0.5"),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        env=subprocess_env(),
    )
    checkpoint = tmp_path / "run" / "checkpoints" / "latest.json"
    deadline = time.time() + 90
    while time.time() < deadline and not checkpoint.exists():
        time.sleep(0.2)
    time.sleep(1.0)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    saved = json.loads(checkpoint.read_text())["counters"]
    resumed = subprocess.run(
        _train_command(tmp_path, predictor_checkpoint, "--set", f"frames={saved['frames'] + 1000}", "--resume"),
        capture_output=True,
        text=True,
        timeout=120,
        env=subprocess_env(),
    )
    assert resumed.returncode == 0, resumed.stderr
    final = json.loads(resumed.stdout.strip().splitlines()[-1])
    assert final["frames"] >= saved["frames"] + 1000
    assert final["chunks"] > saved["chunks"]


def test_resume_refuses_a_checkpoint_of_another_method(tmp_path, predictor_checkpoint):
    config = _config(tmp_path, predictor_checkpoint, "random", frames=1000)
    run, _ = prepare_run(config, resume=False)
    ActiveTrainer.from_config(config, run).train()
    other = _config(tmp_path, predictor_checkpoint, "passive", frames=1000, run_dir=str(tmp_path / "random"))
    with pytest.raises(InputError) as err:
        ActiveTrainer.from_config(other, run, resume_from=run.latest_checkpoint())
    assert "method 'random'" in err.value.problem


def test_infogain_trains_with_finite_non_negative_rewards_and_knowledge_columns(tmp_path, predictor_checkpoint):
    config = _config(
        tmp_path,
        predictor_checkpoint,
        "infogain",
        frames=2000,
        eval_every=1000,
        **{"intrinsic.info_gain_hypotheses": 16, "knowledge.worlds": 2, "knowledge.hypotheses": 16},
    )
    run, _ = prepare_run(config, resume=False)
    gains = []

    class Gains(TrainingObserver):
        def on_chunk(self, trainer, chunk, metrics):
            gains.append(chunk.info_gain[chunk.transition])

    result = ActiveTrainer.from_config(config, run, observers=[Gains()]).train()
    gains = np.concatenate(gains)
    assert np.isfinite(gains).all() and gains.mean() > 0  # an entropy drop on average: the observer learns
    assert result.counters.updates > 0  # the RQN learns from the reward
    curve = json.loads((tmp_path / "infogain" / CURVE_FILE).read_text())
    for column in ("entropy", "p_true", "force_accuracy", "mass_accuracy"):
        assert len(curve[column]) == len(curve["frames"])
    assert curve["entropy"][0] == pytest.approx(np.log(16)) and curve["entropy"][-1] < curve["entropy"][0]
    assert curve["strategies"]["trials"] >= 2 and set(curve["strategies"]["share"]) >= {"throwing", "unclear"}


def test_separate_play_phases_reach_the_observer(tmp_path, predictor_checkpoint):
    """The separate framework's experience starts after an agent phase: its followed worlds are met mid-episode and
    must still be scored (they were not: its knowledge columns stayed at the prior)."""
    config = _config(
        tmp_path,
        predictor_checkpoint,
        "separate",
        frames=2000,
        eval_every=1000,
        learn_start=64,
        **{
            "separate.agent_actions_per_loop": 128,
            "separate.frames_per_loop": 1000,
            "separate.probe_actions": 0,
            "knowledge.worlds": 2,
            "knowledge.hypotheses": 16,
        },
    )
    run, _ = prepare_run(config, resume=False)
    ActiveTrainer.from_config(config, run).train()
    curve = json.loads((tmp_path / "separate" / CURVE_FILE).read_text())
    assert curve["entropy"][0] == pytest.approx(np.log(16)) and curve["entropy"][-1] < curve["entropy"][0]
    assert curve["strategies"]["trials"] >= 2
