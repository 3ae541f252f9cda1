"""Catch pre-training of the RQN agent (dissertation 4.5, 6.3): reward catch + approach only.

What catch pre-training adds to the actor-learner loop (:mod:`physlearn.training.loop`): the RQN
trainer (:mod:`physlearn.agents.trainer`) learns from every chunk, an episode ends on a catch or
after ``max_episode_actions`` actions, epsilon follows the dissertation's schedule over finished
episodes of all worlds, and the budget is ``total_actions`` (``max_minutes`` only a wall-clock cap).

Besides the loop's ``perf/``, ``rollout/`` and ``agent/`` tags it logs ``agent/success_rate`` and
``agent/actions_to_catch`` (over the episodes finished since the last line, with exploration).
Checkpoints hold the learner (online and target networks, optimiser) and the counters.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from physlearn.agents.config import RQNTrainingConfig
from physlearn.agents.trainer import RQNTrainer
from physlearn.config import BUDGET_MAX_ACTIONS, load_config, option
from physlearn.devices import device_option, set_learner_threads, threads_option
from physlearn.distributed.runner import WorkerPoolConfig
from physlearn.distributed.workers import Chunk, WorkerSpec
from physlearn.training.loop import ActorLearnerLoop, LogWindow, LoopConfig, LoopParts

CHECKPOINT_KIND = "catch-agent"


@dataclass
class RolloutConfig(WorkerPoolConfig):
    max_episode_actions: int = option(
        500, "an episode ends after this many actions without a catch", min=1, max=100_000
    )


@dataclass
class CatchConfig(RQNTrainingConfig, LoopConfig):
    seed: int = option(0, "random seed of everything")
    run_dir: str = option("runs/catch", "run directory")
    device: str = device_option()
    threads: int = threads_option()
    total_actions: int = option(
        5_000_000,
        "budget: environment actions (all worlds); one seed then gives the same agent on any machine",
        min=1,
        max=BUDGET_MAX_ACTIONS,
    )
    max_minutes: float = option(
        0.0,
        "cap: wall-clock minutes (stop and checkpoint when reached; the result's reason is 'time'; 0: none)",
        min=0.0,
    )
    rollout: RolloutConfig = option(RolloutConfig(), "rollout workers")


class CatchTrainer(LoopParts):
    """Catch pre-training on the actor-learner loop; ``train()`` runs to the budget."""

    def __init__(self, config: CatchConfig, run=None, resume_from: str | Path | None = None, on_chunk=None):
        set_learner_threads(config.threads)
        self.config = config
        self.run = run
        self.loop = ActorLearnerLoop(config, config.rollout, config.seed, run)
        self.agent = RQNTrainer(config, config.seed, self.loop.store.publish, config.device)
        self.loop.trainer = self.agent
        self.loop.on_chunk = on_chunk
        if resume_from is not None:
            meta = self.agent.load_agent(resume_from)
            self.loop.restore(meta.get("counters", {}))
        r = config.rollout
        spec = WorkerSpec(
            n_worlds=r.worlds_per_worker, hidden=config.agent.hidden, max_episode_actions=r.max_episode_actions
        )
        self.loop.start_workers(spec)
        self._deadline = float("inf")

    # -- the program the loop runs ----------------------------------------------------------

    def epsilon(self) -> float:
        return self.config.epsilon.value(self.counters.episodes)

    def process(self, chunk: Chunk) -> dict[str, float]:
        self.agent.observe(chunk)
        return self.agent.learn(chunk.n_transitions)

    def budget_reached(self) -> str | None:
        if self.counters.actions >= self.config.total_actions:
            return "budget"
        if time.perf_counter() >= self._deadline:
            return "time"
        return None

    def log_step(self) -> int:
        return self.counters.actions

    def log_metrics(self, window: LogWindow) -> dict[str, float | None]:
        caught = [e.actions for e in window.episodes if e.caught]
        return {
            "agent/success_rate": len(caught) / len(window.episodes) if window.episodes else None,
            "agent/actions_to_catch": float(np.mean(caught)) if caught else None,
        }

    def finish(self) -> None:
        """Nothing to add at the end of catch training."""

    def save(self, name: str = "latest") -> Path | None:
        if self.run is None:
            return None
        meta = self.loop.checkpoint_meta(
            CHECKPOINT_KIND, self.counters.actions, self.config, hidden=self.config.agent.hidden
        )
        return self.run.save_checkpoint(name, self.agent.get_state(), meta)

    def train(self, stop=None, progress=None) -> dict:
        began = time.perf_counter()
        start_actions = self.counters.actions
        minutes = self.config.max_minutes
        self._deadline = began + minutes * 60 if minutes > 0 else float("inf")
        reason = self.loop.train(self, stop, progress)
        return {
            "reason": reason,
            **self.counters.to_dict(),  # totals over every run of this directory
            "actions_this_run": self.counters.actions - start_actions,
            "seconds_this_run": time.perf_counter() - began,
            "epsilon": self.epsilon(),
            "restarts": self.runner.restarts,
        }


def load_catch_config(path, overrides) -> CatchConfig:
    return load_config(CatchConfig, path, overrides)


__all__ = ["CatchConfig", "CatchTrainer", "RolloutConfig", "load_catch_config"]
