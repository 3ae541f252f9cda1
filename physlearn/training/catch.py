"""Catch pre-training of the RQN agent (dissertation 4.5, 6.3): reward catch + approach only.

An episode ends on a catch or after ``max_episode_actions`` actions. Rollout workers (Ray actors,
or plain objects with ``--serial``) run batched worlds and return chunks; the driver adds them
to replay, runs the learner so that it trains on ``replay_ratio`` sampled transitions per
environment action, and publishes weights every ``publish_every`` updates. Epsilon follows the
seed's schedule over finished episodes of all worlds (:mod:`physlearn.agents.epsilon`).

TensorBoard / metrics.jsonl: ``agent/success_rate`` and ``agent/actions_to_catch`` (over
episodes finished since the last log line, with exploration), ``agent/epsilon``,
``agent/td_loss``, ``agent/q_mean``, ``perf/env_frames_per_s``, ``perf/updates_per_s``,
``rollout/policy_lag`` (learner version when a chunk arrives minus the version it acted with),
``rollout/chunk_actions``, ``rollout/chunk_mb``, ``rollout/worker_restarts``.

Checkpoints hold the learner (online and target networks, optimiser) and the counters; replay is
not saved, so a resumed run refills it before it trains again.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from physlearn.config import config_from_dict, config_to_dict, option
from physlearn.distributed.runner import WorkerPoolConfig


@dataclass
class AgentConfig:
    hidden: int = option(22, "LSTM hidden size of the RQN (the seed: 22)", min=1, max=1024)
    gamma: float = option(0.9, "discount (the seed: 0.9)", min=0.0, max=1.0)
    lr: float = option(1e-3, "Adam learning rate", min=0.0, max=1.0)
    batch_size: int = option(512, "learner minibatch size", min=1, max=65536)
    target_update_every: int = option(250, "learner updates between target-network copies", min=1)
    double: bool = option(True, "Double DQN targets (online argmax, target value)")
    huber: bool = option(True, "Huber TD loss instead of the seed's squared error")
    grad_clip: float = option(10.0, "gradient norm clip (0: none)", min=0.0)


@dataclass
class EpsilonConfig:
    start: float = option(0.99, "epsilon at the first episode", min=0.0, max=1.0)
    decay: float = option(0.9995, "factor applied every `every_episodes` finished episodes", min=0.0, max=1.0)
    every_episodes: int = option(2, "finished episodes (all worlds together) per decay step", min=1)
    floor: float = option(0.01, "lowest epsilon", min=0.0, max=1.0)


@dataclass
class RolloutConfig(WorkerPoolConfig):
    max_episode_actions: int = option(500, "an episode ends after this many actions without a catch", min=1)


@dataclass
class CatchConfig:
    seed: int = option(0, "random seed of everything")
    run_dir: str = option("runs/catch", "run directory")
    total_actions: int = option(20_000_000, "budget: environment actions (all worlds)", min=1)
    max_minutes: float = option(10.0, "budget: wall-clock minutes (stop and checkpoint when reached)", min=0.0)
    replay_capacity: int = option(500_000, "replay size in actions", min=2)
    learn_start: int = option(10_000, "transitions in replay before the learner starts", min=1)
    replay_ratio: float = option(4.0, "sampled transitions trained on per environment action", min=0.0)
    publish_every: int = option(20, "learner updates between weight publishes", min=1)
    log_every_s: float = option(10.0, "seconds between metric lines", min=0.0)
    checkpoint_every_s: float = option(120.0, "seconds between checkpoints", min=0.0)
    serial: bool = option(False, "run the workers in this process without Ray")
    agent: AgentConfig = option(AgentConfig(), "the RQN and its learner")
    epsilon: EpsilonConfig = option(EpsilonConfig(), "exploration schedule")
    rollout: RolloutConfig = option(RolloutConfig(), "rollout workers")


class CatchTrainer:
    """Owns the learner, replay, parameter store and runner; ``train()`` runs to the budget."""

    def __init__(self, config: CatchConfig, run=None, resume_from: str | Path | None = None, on_chunk=None):
        import torch

        from physlearn.agents.dqn import DQNLearner
        from physlearn.agents.epsilon import EpsilonSchedule
        from physlearn.distributed.params import ParameterStore
        from physlearn.replay import FrameReplay

        torch.set_num_threads(1)
        self.config = config
        self.run = run
        self.on_chunk = on_chunk
        a = config.agent
        self.learner = DQNLearner(a.hidden, a.gamma, a.lr, a.target_update_every, a.double, a.huber, a.grad_clip, seed=config.seed)
        e = config.epsilon
        self.schedule = EpsilonSchedule(e.start, e.decay, e.every_episodes, e.floor)
        self.replay = FrameReplay(config.replay_capacity, seed=config.seed)
        self.counters = {"actions": 0, "episodes": 0, "caught": 0, "updates": 0, "chunks": 0, "version": 0, "seconds": 0.0}
        if resume_from is not None:
            self._load(resume_from)
        self.store = ParameterStore(use_ray=not config.serial)
        self.store.version = self.counters["version"] - 1
        self.store.publish(self.learner.get_weights())
        r = config.rollout
        kwargs = {"n_worlds": r.worlds_per_worker, "seed": config.seed + 1000 * self.counters["chunks"], "hidden": a.hidden, "max_episode_actions": r.max_episode_actions}
        if config.serial:
            from physlearn.distributed.runner import SerialRunner

            self.runner = SerialRunner(r.workers, kwargs)
        else:
            from physlearn.distributed.runner import RayRunner, init_ray

            self.ray_mode = init_ray(r.num_cpus, r.address)
            self.runner = RayRunner(r.workers, kwargs, r.max_restarts, latest=self.store.latest)

    # -- checkpoints --------------------------------------------------------------------

    def _load(self, path) -> None:
        from physlearn.agents.dqn import load_learner_checkpoint

        meta = load_learner_checkpoint(self.learner, path, self.config.agent.hidden)
        self.counters.update(meta.get("counters", {}))
        self.learner.updates = int(self.counters["updates"])

    def save(self, name: str = "latest") -> Path | None:
        if self.run is None:
            return None
        self.counters["version"] = self.store.version + 1
        meta = {"step": int(self.counters["actions"]), "kind": "catch-agent", "hidden": self.config.agent.hidden, "config": config_to_dict(self.config), "counters": dict(self.counters)}
        return self.run.save_checkpoint(name, self.learner.get_state(), meta)

    # -- the loop -----------------------------------------------------------------------

    def epsilon(self) -> float:
        return self.schedule.value(self.counters["episodes"])

    def train(self, stop=None, progress=None) -> dict:
        cfg = self.config
        r = cfg.rollout
        began = time.perf_counter()
        seconds0 = self.counters["seconds"]
        deadline = began + cfg.max_minutes * 60 if cfg.max_minutes > 0 else float("inf")
        last_log = last_ckpt = began
        window = {"episodes": 0, "caught": 0, "catch_actions": 0, "frames": 0, "updates": 0, "lag": [], "td": [], "q": [], "chunk_actions": [], "chunk_mb": []}
        start_actions = self.counters["actions"]
        budget_left = lambda: cfg.total_actions - self.counters["actions"]  # noqa: E731
        for w in range(r.workers):
            self.runner.submit(w, r.chunk_actions, self.epsilon(), *self.store.latest())
        updates_owed = 0.0
        finished_reason = "budget"
        while True:
            chunk = self.runner.collect()
            worker = chunk["worker"]
            n = int(chunk["transition"].sum())
            self.replay.add_chunk((worker, chunk["incarnation"]), chunk)
            self.counters["actions"] += n
            self.counters["chunks"] += 1
            for actions, caught in chunk["episodes"]:
                self.counters["episodes"] += 1
                window["episodes"] += 1
                if caught:
                    self.counters["caught"] += 1
                    window["caught"] += 1
                    window["catch_actions"] += actions
            window["frames"] += chunk["actions"].size * 5
            window["lag"].append(self.store.version - chunk["version"])
            window["chunk_actions"].append(chunk["actions"].size)
            window["chunk_mb"].append(chunk["next_obs"].nbytes / 1e6)
            if self.on_chunk is not None:
                self.on_chunk(self, chunk)
            now = time.perf_counter()
            out_of_time = now >= deadline or bool(stop)
            if budget_left() > 0 and not out_of_time:
                self.runner.submit(worker, r.chunk_actions, self.epsilon(), *self.store.latest())
            # learn: replay_ratio sampled transitions per environment action
            if len(self.replay) >= cfg.learn_start or self.replay.transitions_added >= cfg.learn_start:
                updates_owed += n * cfg.replay_ratio / cfg.agent.batch_size
                while updates_owed >= 1:
                    m = self.learner.step(self.replay.sample(cfg.agent.batch_size))
                    updates_owed -= 1
                    self.counters["updates"] += 1
                    window["updates"] += 1
                    window["td"].append(m["agent/td_loss"])
                    window["q"].append(m["agent/q_mean"])
                    if self.counters["updates"] % cfg.publish_every == 0:
                        self.store.publish(self.learner.get_weights())
            now = time.perf_counter()
            self.counters["seconds"] = seconds0 + now - began
            if progress is not None:
                progress(self)
            if self.run is not None and (now - last_log >= cfg.log_every_s or self.runner.pending() == 0):
                self._log(window, now - last_log)
                window = {k: ([] if isinstance(v, list) else 0) for k, v in window.items()}
                last_log = now
            if self.run is not None and cfg.checkpoint_every_s > 0 and now - last_ckpt >= cfg.checkpoint_every_s:
                self.save()
                last_ckpt = now
            if self.runner.pending() == 0:
                if out_of_time:
                    finished_reason = "stopped" if stop else "time"
                break
        self.save()
        self.runner.shutdown()
        return {"reason": finished_reason, "actions": self.counters["actions"] - start_actions, "seconds": time.perf_counter() - began, **self.counters, "epsilon": self.epsilon(), "restarts": self.runner.restarts}

    def _log(self, w: dict, seconds: float) -> None:
        seconds = max(seconds, 1e-9)
        metrics = {
            "agent/epsilon": self.epsilon(),
            "agent/success_rate": w["caught"] / w["episodes"] if w["episodes"] else None,
            "agent/actions_to_catch": w["catch_actions"] / w["caught"] if w["caught"] else None,
            "agent/td_loss": float(np.mean(w["td"])) if w["td"] else None,
            "agent/q_mean": float(np.mean(w["q"])) if w["q"] else None,
            "agent/episodes": self.counters["episodes"],
            "agent/updates": self.counters["updates"],
            "perf/env_frames_per_s": w["frames"] / seconds,
            "perf/updates_per_s": w["updates"] / seconds,
            "rollout/policy_lag": float(np.mean(w["lag"])) if w["lag"] else None,
            "rollout/policy_lag_max": float(np.max(w["lag"])) if w["lag"] else None,
            "rollout/chunk_actions": float(np.mean(w["chunk_actions"])) if w["chunk_actions"] else None,
            "rollout/chunk_mb": float(np.mean(w["chunk_mb"])) if w["chunk_mb"] else None,
            "rollout/worker_restarts": self.runner.restarts,
            "rollout/version": self.store.version,
        }
        self.run.log(self.counters["actions"], metrics)


def load_catch_config(path, overrides) -> CatchConfig:
    from physlearn.config import load_config

    return load_config(CatchConfig, path, overrides)


__all__ = ["CatchConfig", "CatchTrainer", "config_from_dict", "load_catch_config", "field"]
