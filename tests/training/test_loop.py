"""Catch pre-training and active learning are two programs of one actor-learner loop."""

from __future__ import annotations

import dataclasses
import json

import pytest

from physlearn.config import load_config
from physlearn.runs import Run
from physlearn.training.active import ActiveConfig, ActiveTrainer
from physlearn.training.catch import CatchTrainer, load_catch_config
from physlearn.training.loop import ActorLearnerLoop, Periodic, RunCounters

#: The tiny loop both programs run under (the same keys in the catch and the active configs).
LOOP = [
    "serial=true",
    "learn_start=200",
    "replay_ratio=1.0",
    "agent.batch_size=32",
    "agent.hidden=6",
    "rollout.worlds_per_worker=8",
    "rollout.chunk_actions=16",
    "log_every=256",
    "log_every_s=0",
    "checkpoint_every_s=0",
]
CATCH = [*LOOP, "rollout.max_episode_actions=30", "max_minutes=0"]
ACTIVE = [
    "method=concurrent",
    *LOOP,
    "predictor.batch_size=256",
    "test_trials=1",
    "test_samples=200",
    "eval_every=1000",
]
LOOP_TAGS = {
    "perf/env_frames_per_s",
    "perf/updates_per_s",
    "rollout/policy_lag",
    "rollout/policy_lag_max",
    "rollout/chunk_actions",
    "rollout/chunk_mb",
    "rollout/worker_restarts",
    "rollout/version",
}
AGENT_TAGS = {
    "agent/td_loss",
    "agent/q_mean",
    "agent/epsilon",
    "agent/updates",
    "agent/target_copies",
    "agent/episodes",
}


def _catch(tmp_path, budget: int, resume=None) -> CatchTrainer:
    config = load_catch_config(None, CATCH + [f"run_dir={tmp_path / 'catch'}", f"total_actions={budget}"])
    return CatchTrainer(config, Run(tmp_path / "catch", tensorboard=False), resume_from=resume)


def _active(tmp_path, predictor, budget: int, resume=None) -> ActiveTrainer:
    config = load_config(
        ActiveConfig,
        None,
        ACTIVE + [f"run_dir={tmp_path / 'active'}", f"predictor.checkpoint={predictor}", f"frames={budget}"],
    )
    trainer = ActiveTrainer.from_config(config, Run(tmp_path / "active", tensorboard=False), resume_from=resume)
    trainer.start()  # its workers, as the catch trainer starts them in its constructor
    return trainer


def _tags(run_dir) -> set[str]:
    return {
        key for line in Run(run_dir, tensorboard=False).read_metrics() for key in line if key not in ("step", "time")
    }


def _saved_counters(run_dir) -> dict:
    return json.loads((run_dir / "checkpoints" / "latest.json").read_text())["counters"]


def test_catch_and_active_learning_log_the_same_loop_tags(tmp_path, predictor_checkpoint):
    catch, active = _catch(tmp_path, 1500), _active(tmp_path, predictor_checkpoint, 6000)
    assert type(catch.loop) is ActorLearnerLoop and type(active.loop) is ActorLearnerLoop
    catch.train()
    active.train()
    catch_tags, active_tags = _tags(tmp_path / "catch"), _tags(tmp_path / "active")
    loop_only = lambda tags: {t for t in tags if t.startswith(("perf/", "rollout/"))}  # noqa: E731
    assert loop_only(catch_tags) == loop_only(active_tags) == LOOP_TAGS
    assert AGENT_TAGS <= catch_tags and AGENT_TAGS <= active_tags  # q_mean and td_loss from the one RQN trainer
    assert catch.counters.updates > 0 and active.counters.updates > 0


@pytest.mark.parametrize("program", ["catch", "active"])
def test_checkpoint_and_resume_continue_the_loop_counters(tmp_path, predictor_checkpoint, program):
    make = (
        (lambda budget, resume=None: _catch(tmp_path, budget, resume))
        if program == "catch"
        else (lambda budget, resume=None: _active(tmp_path, predictor_checkpoint, budget, resume))
    )
    first = make(1000 if program == "catch" else 3000)
    first.train()
    run_dir = tmp_path / program
    saved = _saved_counters(run_dir)
    loop_fields = [f.name for f in dataclasses.fields(RunCounters)]
    assert set(loop_fields) <= set(saved)
    assert {k: saved[k] for k in loop_fields} == first.counters.to_dict()
    assert saved["version"] == first.store.version + 1 and saved["updates"] == first.learner.updates > 0
    assert saved["target_copies"] == first.learner.target_copies
    resumed = make(2000 if program == "catch" else 6000, resume=Run(run_dir, tensorboard=False).latest_checkpoint())
    # The counters continue, the store's version continues from the saved one, the learner keeps its updates.
    assert resumed.counters.to_dict() == {k: saved[k] for k in loop_fields}
    assert resumed.store.version == saved["version"] and resumed.learner.updates == saved["updates"]
    # Workers start on new seeds (the chunks already played move them on): other worlds than the first run's.
    fresh = make(1)
    assert not (fresh.runner.workers[0].obs == resumed.runner.workers[0].obs).all()
    resumed.train()
    after = _saved_counters(run_dir)
    assert (
        after["chunks"] > saved["chunks"]
        and after["actions"] > saved["actions"]
        and after["episodes"] >= saved["episodes"]
    )


def test_periodic_hooks_fire_on_counts_and_on_an_optional_time_cap():
    count = {"n": 0}
    fired = []
    hook = Periodic(lambda: fired.append(count["n"]), lambda: count["n"], every=100)
    hook.start(now=0.0)
    for n in (50, 99, 100, 150, 320, 350, 400):
        count["n"] = n
        hook.maybe_fire(now=1e9)  # no time cap: the clock does not matter
    assert fired == [100, 320, 400]
    capped = Periodic(lambda: fired.append(-1), lambda: 0, every=0, every_s=5.0)
    capped.start(now=0.0)
    assert not capped.maybe_fire(now=4.0) and capped.maybe_fire(now=5.0) and not capped.maybe_fire(now=9.0)
