"""``physlearn bench rqn``: the RQN learner's updates per CPU-second, their efficiency, and batch 1 beside them.

What the actor-learner loop pays per RQN update, alone: a minibatch sampled from a filled
:class:`~physlearn.replay.FrameReplay` and one :meth:`~physlearn.agents.dqn.DQNLearner.update_from_batch` on it,
with the RQN and learner of the experiment config's concurrent unit (``--config``, default ``compare``; its
``active.rqn.agent``: hidden size, batch size, Double DQN, Huber, clip). At the agent's batch size this is what caps
``physlearn bench concurrent``'s learner; batch 1 is the dissertation's update (one transition per action, the
batch-size-one loop's). Three things are measured beside it, in the same rounds:

- the same update on a replay of raw frames (``frames replay``: the replay before it stored the RQN's inputs,
  :class:`~physlearn.agents.rqn.RQNInputs`): ``encoding_speedup`` is the trainer's replay's updates/s over it;
- batch 1 on the trainer's replay: ``ratio`` is sampled transitions per CPU-second at the agent's batch over it;
- the update's matrix products as plain ``torch.mm`` of the same shapes (:mod:`physlearn.bench.gemm`):
  ``efficiency`` is the update's FLOP/s (its counted FLOPs, sample and update time) over theirs.

Torch gets one thread and time is the calling thread's CPU time, so a neighbour's load on the shared machine
costs no side; the variants alternate in rounds (``--seconds`` each in all, default 6), so a change of machine state
hits them alike. Besides updates/s it splits an update's time into the replay sample and the learner's update.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
import torch

from physlearn.agents.config import AgentConfig
from physlearn.agents.dqn import DQNLearner
from physlearn.agents.rqn import RQNInputs
from physlearn.bench import print_result, print_table
from physlearn.bench.concurrent import experiment_settings
from physlearn.bench.gemm import TimedGemms, flops, rqn_update_gemms
from physlearn.replay import FrameReplay
from physlearn.replay.buffer import Encoding
from physlearn.world.constants import FRAMES_PER_ACTION
from physlearn.world.cursor import N_ACTIONS
from physlearn.world.layout import FRAME_SIZE

#: Actions in the replay the batches are drawn from: a unit's whole run fits several times (it is uniform
#: sampling over a buffer far larger than the caches, like a long run's).
REPLAY_ACTIONS = 200_000
#: Worlds the replay's actions come from (one stream of them, as a worker's).
WORLDS = 64
ROUNDS = 3


def filled_replay(seed: int, encoding: Encoding | None = None) -> FrameReplay:
    """A replay of :data:`REPLAY_ACTIONS` random transitions (the speed does not depend on the frames' values),
    stored as ``encoding`` makes them (None: raw frames)."""
    rng = np.random.default_rng(seed)
    replay = FrameReplay(REPLAY_ACTIONS + WORLDS, seed=seed, encoding=encoding)
    frames = rng.normal(size=(WORLDS, FRAMES_PER_ACTION, FRAME_SIZE)).astype(np.float32)
    replay.start_streams(0, frames)
    for step in range(REPLAY_ACTIONS // WORLDS):
        replay.add(
            0,
            rng.integers(0, N_ACTIONS, size=WORLDS),
            rng.normal(size=WORLDS).astype(np.float32),
            np.roll(frames, step + 1, axis=0),
            rng.random(WORLDS) < 0.01,
        )
    return replay


class TimedUpdates:
    """One learner and batch size: ``run`` samples and updates for a time; sample and update timed apart."""

    def __init__(self, agent: AgentConfig, batch: int, replay: FrameReplay, seed: int):
        self.learner = DQNLearner(dataclasses.replace(agent, batch_size=batch), seed=seed)
        self.replay, self.batch = replay, batch
        self.updates, self.sample_s, self.update_s = 0, 0.0, 0.0
        for _ in range(3):  # warm-up, not counted
            self.learner.update_from_batch(replay.sample(batch))

    def run(self, seconds: float) -> None:
        start = time.thread_time()
        while time.thread_time() - start < seconds:
            began = time.thread_time()
            batch = self.replay.sample(self.batch)
            sampled = time.thread_time()
            self.learner.update_from_batch(batch)
            self.sample_s += sampled - began
            self.update_s += time.thread_time() - sampled
            self.updates += 1

    @property
    def seconds(self) -> float:
        return self.sample_s + self.update_s

    def figures(self) -> dict:
        return {
            "updates_per_s": self.updates / self.seconds,
            "transitions_per_s": self.updates * self.batch / self.seconds,
            "sample_ms": 1e3 * self.sample_s / self.updates,
            "update_ms": 1e3 * self.update_s / self.updates,
        }


def run(args) -> int:
    seconds = args.seconds if args.seconds is not None else 6.0
    agent = experiment_settings(args.config, args.overrides).unit.rqn.agent
    gemms = rqn_update_gemms(agent.batch_size, agent.hidden, agent.double)
    previous = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        encoded = filled_replay(args.seed, RQNInputs())
        variants = {
            "trainer's replay": TimedUpdates(agent, agent.batch_size, encoded, args.seed),
            "frames replay": TimedUpdates(agent, agent.batch_size, filled_replay(args.seed), args.seed),
            "batch 1": TimedUpdates(agent, 1, encoded, args.seed),
        }
        reference = TimedGemms(gemms, args.seed)
        for _ in range(ROUNDS):
            for variant in variants.values():
                variant.run(seconds / ROUNDS)
            reference.run(seconds / ROUNDS)
    finally:
        torch.set_num_threads(previous)
    figures = {name: variant.figures() for name, variant in variants.items()}
    print(
        f"RQN updates (hidden {agent.hidden}, double {agent.double}, huber {agent.huber}, clip {agent.grad_clip:g}):"
        f" replay sample + DQNLearner.update_from_batch, torch threads = 1, per CPU-second of the thread"
    )
    print_table(
        ["variant", "batch", "updates/s", "transitions/s", "ms per update", "of which: sample ms", "update ms"],
        [
            [
                name,
                variants[name].batch,
                f["updates_per_s"],
                f["transitions_per_s"],
                1e3 / f["updates_per_s"],
                f["sample_ms"],
                f["update_ms"],
            ]
            for name, f in figures.items()
        ],
    )
    big, before, one = figures["trainer's replay"], figures["frames replay"], figures["batch 1"]
    update_flops = flops(gemms)
    update_flops_per_s = update_flops * big["updates_per_s"]
    print(
        f"an update's matrix products: {update_flops / 1e6:.1f} MFLOP; the update {update_flops_per_s / 1e9:.1f}"
        f" GFLOP/s, the same products as torch.mm {reference.flops_per_s / 1e9:.1f} GFLOP/s:"
        f" efficiency {update_flops_per_s / reference.flops_per_s:.3f}"
    )
    print_result(
        {
            "bench": "rqn",
            "batch": agent.batch_size,
            "hidden": agent.hidden,
            "updates_per_s": round(big["updates_per_s"], 1),
            "ms_per_update": round(1e3 / big["updates_per_s"], 3),
            "sample_ms": round(big["sample_ms"], 3),
            "update_ms": round(big["update_ms"], 3),
            "mflop_per_update": round(update_flops / 1e6, 2),
            "update_gflop_per_s": round(update_flops_per_s / 1e9, 2),
            "gemm_gflop_per_s": round(reference.flops_per_s / 1e9, 2),
            "efficiency": round(update_flops_per_s / reference.flops_per_s, 4),
            "frames_replay_updates_per_s": round(before["updates_per_s"], 1),
            "encoding_speedup": round(big["updates_per_s"] / before["updates_per_s"], 3),
            "frames_replay_efficiency": round(update_flops * before["updates_per_s"] / reference.flops_per_s, 4),
            "batch1_updates_per_s": round(one["updates_per_s"], 1),
            "batch1_ms_per_update": round(1e3 / one["updates_per_s"], 3),
            "ratio": round(big["transitions_per_s"] / one["transitions_per_s"], 1),
            "threads": 1,
        }
    )
    return 0
