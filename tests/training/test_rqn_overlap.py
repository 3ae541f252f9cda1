"""``rqn_overlap``: the RQN's updates for one chunk run in a thread of their own while the predictor learns from
the next. On the same chunks they must be the very updates a serial learner runs (same replay contents, same
samples, same order), phase ends and the run's end must settle what is owed, and a checkpoint must carry it."""

from __future__ import annotations

import copy

import pytest
import torch

from physlearn.distributed.workers import RolloutWorker
from physlearn.runs import load_checkpoint, prepare_run
from physlearn.training.active import ActiveTrainer
from tests.training.test_active import _config

#: Enough chunks (8 worlds x 8 actions each) to pass learn_start and owe several updates a chunk.
CHUNKS = 12


def _played_chunks(config, n: int) -> list:
    """``n`` chunks played by one trainer's worker, each chunk played once: both learners below see the same ones."""
    trainer = ActiveTrainer.from_config(config, run=None)
    trainer.agent.publish()  # the weights its workers would start from
    worker = RolloutWorker(0, trainer.worker_spec)
    return [worker.sample(config.rollout.chunk_actions, 0.5, *trainer.store.latest()) for _ in range(n)]


def _learner_after(config, chunks) -> tuple[ActiveTrainer, dict]:
    trainer = ActiveTrainer.from_config(config, run=None)
    for chunk in copy.deepcopy(chunks):  # process() writes the rewards into its chunk
        trainer.process(chunk)
    trainer.settle_updates()  # what finish() settles at the end of a run
    trainer.agent.pay()
    return trainer, trainer.agent.get_state()


@pytest.mark.parametrize("method", ["concurrent", "separate"])
def test_overlapped_updates_are_the_serial_learners_updates(tmp_path, predictor_checkpoint, method):
    extra = {"agent.batch_size": 16}
    if method == "separate":  # an agent phase ends inside the chunks: its updates are settled before it is published
        extra.update({"intrinsic.kind": "loss", "separate.agent_actions_per_loop": 256})
    chunks = _played_chunks(_config(tmp_path, predictor_checkpoint, method, **extra), CHUNKS)
    serial, serial_state = _learner_after(
        _config(tmp_path, predictor_checkpoint, method, rqn_overlap="never", **extra), chunks
    )
    overlap, overlap_state = _learner_after(
        _config(tmp_path, predictor_checkpoint, method, rqn_overlap="always", **extra), chunks
    )
    assert not serial.overlaps and overlap.overlaps
    assert serial.agent.updates == overlap.agent.updates > 20
    assert serial.agent.updates_owed == overlap.agent.updates_owed < 1
    assert serial.agent.target_copies == overlap.agent.target_copies
    for part in ("network", "target"):
        for name, tensor in serial_state[part].items():
            assert torch.equal(tensor, overlap_state[part][name]), (part, name)


def test_auto_overlaps_with_ray_workers_only(tmp_path, predictor_checkpoint, ray_session):
    with_ray = ActiveTrainer.from_config(_config(tmp_path, predictor_checkpoint, "concurrent", serial=False), run=None)
    assert with_ray.overlaps
    assert with_ray.runner is None and with_ray.store.version == -1  # built, not started: no worker, nothing published
    assert not ActiveTrainer.from_config(
        _config(tmp_path, predictor_checkpoint, "concurrent"), run=None
    ).overlaps  # serial
    assert not ActiveTrainer.from_config(
        _config(tmp_path, predictor_checkpoint, "random", rqn_overlap="always"), run=None
    ).overlaps


def test_a_checkpoint_settles_the_background_updates_and_carries_the_fraction_owed(tmp_path, predictor_checkpoint):
    # 64 actions a chunk at 10.5 transitions per action and batch 64: 10.5 updates a chunk, from the second one
    # (learn_start 100), so after four chunks half an update is owed.
    config = _config(tmp_path, predictor_checkpoint, "concurrent", rqn_overlap="always", replay_ratio=10.5)
    run, _ = prepare_run(config, resume=False)
    trainer = ActiveTrainer.from_config(config, run)
    for chunk in _played_chunks(config, 4):
        trainer.process(chunk)
    assert trainer._paying is not None  # the last chunk's updates are running
    path = trainer.save()
    assert trainer._paying is None and trainer.agent.updates == 10 + 11 + 10
    counters = load_checkpoint(path)[1]["counters"]
    assert counters["updates"] == 31 and counters["updates_owed"] == 0.5
    resumed = ActiveTrainer.from_config(config, run, resume_from=path)
    assert resumed.agent.updates_owed == 0.5 and resumed.agent.updates == 31
