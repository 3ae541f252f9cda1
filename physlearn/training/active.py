"""Active learning in one new world: a pre-trained predictor keeps learning from what is played there.

Four ways to feed it, on equal budgets of fresh frames (``frames``), all on the actor-learner
(rollout workers as Ray actors, or in-process with ``serial``):

* ``concurrent`` (dissertation 5.2): the RQN plays; every frame trains the predictor once;
  each action is rewarded with ``lambda_r x`` its frames' mean loss drop across the update that
  used them, plus catch and approach; the RQN learns from replay as it plays.
* ``separate`` (5.1): loops of (a) training the RQN against the *frozen* predictor's loss (these
  frames teach the agent only, and do not count as the predictor's experience), then (b) playing
  ``separate.frames_per_loop`` frames with it, each training the predictor once.
* ``random``: a random agent plays; ``passive``: the cursor never moves (pure observation).

The predictor's learning curve (its loss on the world's held-out test set against frames of
experience) is evaluated every ``eval_every`` frames and written to ``curve.json``; it is what
:mod:`physlearn.experiments.compare` gathers. Beside the loss on all test windows it records the
loss on the *free-flight* windows (no contact, nothing held), where only the world's hidden
forces and damping change velocities. Deviation from the seed, for equal budgets: every
method trains the predictor online, one pass over each fresh frame (the seed re-trained 50
epochs on the separate framework's recorded episodes).

Chapter 7's remedies are options: a larger ``intrinsic.lambda_free/lambda_held``, separate
learning rates (``predictor.lr`` and ``agent.lr``), and an epsilon that restarts when the
intrinsic reward fades (``epsilon_restart``).

Interruption: Ctrl-C or SIGTERM writes a last checkpoint (predictor, learner, counters, curve);
``resume`` continues from the latest one with the same counters. Replay is not saved, so a
resumed run refills it before the RQN trains again.
"""

from __future__ import annotations

import dataclasses
import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np
import torch

from physlearn.config import config_to_dict, option
from physlearn.errors import InputError
from physlearn.distributed.runner import WorkerPoolConfig
from physlearn.training.catch import AgentConfig, EpsilonConfig
from physlearn.training.intrinsic import IntrinsicConfig, OnlinePredictor, action_windows, intrinsic_rewards
from physlearn.world.constants import FRAMES_PER_ACTION, OPENING_FRAMES, TRIAL_FRAMES

METHODS = ("concurrent", "separate", "random", "passive")
#: Which rollout policy each method plays with.
_POLICY = {"concurrent": "rqn", "separate": "rqn", "random": "random", "passive": "passive"}
#: The intrinsic signal each framework rewards (intrinsic.kind: auto).
_OWN_SIGNAL = {"concurrent": "loss_drop", "separate": "loss"}
CURVE_FILE = "curve.json"
CHECKPOINT_KIND = "physlearn.active"


@dataclass
class OnlinePredictorConfig:
    checkpoint: str = option("", "pre-trained predictor checkpoint (`physlearn predictor pretrain`); required")
    lr: float = option(1e-4, "Adam learning rate of the predictor in the new world", min=0.0, max=1.0)
    batch_size: int = option(1024, "predictor minibatch (the seed trained with batch 1)", min=1, max=1 << 20)


@dataclass
class SeparateConfig:
    agent_actions_per_loop: int = option(20_000, "actions (all worlds) the RQN trains against the frozen predictor each loop", min=1)
    frames_per_loop: int = option(20_000, "frames played with the trained agent per loop; each trains the predictor once", min=FRAMES_PER_ACTION)
    play_epsilon: float = option(0.05, "epsilon while recording a loop's frames", min=0.0, max=1.0)


@dataclass
class EpsilonRestartConfig:
    below: float = option(0.0, "restart epsilon when the mean intrinsic reward per action falls below this (0: never)", min=0.0)
    to: float = option(0.5, "epsilon after a restart", min=0.0, max=1.0)
    patience_chunks: int = option(20, "chunks the intrinsic reward must stay low before a restart", min=1)


@dataclass
class ActiveRolloutConfig(WorkerPoolConfig):
    chunk_actions: int = option(16, "actions of every world per worker call", min=1, max=10000)
    episode_actions: int = option((TRIAL_FRAMES - OPENING_FRAMES) // FRAMES_PER_ACTION, "actions per episode (a trial of 1800 frames); a world then restarts from a new start state", min=1)


@dataclass
class ActiveConfig:
    seed: int = option(0, "random seed of everything")
    run_dir: str = option("runs/active", "run directory")
    method: str = option("concurrent", "who feeds the predictor", choices=METHODS)
    setup: list[Any] = option([0, 3, 0, 3, -3, 0, "B"], "the new world [AB, AC, AD, BC, BD, CD, heavy] (the seed's first experiment world)")
    frames: int = option(200_000, "budget: fresh frames of experience for the predictor", min=1)
    eval_every: int = option(20_000, "frames of experience between test-loss evaluations", min=1)
    test_trials: int = option(20, "held-out test trials of this world (half passive, half with the random interactor)", min=1)
    test_samples: int = option(20_000, "test windows scored at each evaluation (a fixed random sample)", min=1)
    agent_checkpoint: str = option("", "pre-trained catch agent (`physlearn agent pretrain-catch`); '' starts the RQN from scratch")
    predictor: OnlinePredictorConfig = option(OnlinePredictorConfig(), "the predictor in the new world")
    intrinsic: IntrinsicConfig = option(IntrinsicConfig(), "intrinsic reward (concurrent: loss drop; separate: loss)")
    agent: AgentConfig = option(AgentConfig(), "the RQN and its learner")
    epsilon: EpsilonConfig = option(EpsilonConfig(start=0.5, decay=0.99, every_episodes=1, floor=0.05), "exploration schedule over finished episodes")
    epsilon_restart: EpsilonRestartConfig = option(EpsilonRestartConfig(), "chapter 7: restart epsilon when the intrinsic reward fades")
    separate: SeparateConfig = option(SeparateConfig(), "the separate framework's loops")
    rollout: ActiveRolloutConfig = option(ActiveRolloutConfig(), "rollout workers")
    replay_capacity: int = option(200_000, "replay size in actions", min=2)
    learn_start: int = option(2_000, "transitions in replay before the RQN trains", min=1)
    replay_ratio: float = option(1.0, "sampled transitions the RQN trains on per action", min=0.0)
    publish_every: int = option(10, "RQN updates between weight publishes", min=1)
    log_every_s: float = option(5.0, "seconds between metric lines", min=0.0)
    checkpoint_every_s: float = option(60.0, "seconds between checkpoints (0: only at the end)", min=0.0)
    serial: bool = option(False, "run the workers in this process without Ray")
    threads: int = option(1, "torch threads of the learner", min=1)


def world_test_set(config: ActiveConfig, directory: Path):
    """The world's held-out test set (generated once into ``directory``): its windows, a fixed random
    sample of them, and the sample's *free-flight* subset (see :func:`free_flight`)."""
    from physlearn.data.generate import DataConfig, generate
    from physlearn.data.shards import MANIFEST, load_trials
    from physlearn.data.windows import WindowedSamples

    if not (directory / MANIFEST).exists():
        data = DataConfig(name="world_test", trials=config.test_trials, interactive_fraction=0.5, no_force_fraction=0.0, setup=list(config.setup), seed=config.seed + 7919, trials_per_shard=config.test_trials, workers=0)
        generate(data, directory, progress=False)
    samples = WindowedSamples(load_trials(directory).frames)
    rng = np.random.default_rng(np.random.SeedSequence([config.seed, 17]))
    index = np.sort(rng.choice(len(samples), size=min(config.test_samples, len(samples)), replace=False))
    inputs, targets = samples.batch(index)
    return samples, index, index[free_flight(inputs, targets)]


#: A window is free flight when every puck stays this far beyond touching another puck or a wall.
FREE_FLIGHT_MARGIN = 0.05


def free_flight(inputs: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """Which windows (B,) have no contact and no held puck in their 5 input frames and target.

    There a puck's velocity changes only by damping and the world's hidden pair forces, so the
    loss on these windows is where learning a world's masses and forces shows; on all windows it
    is dominated by collisions.
    """
    from physlearn.world.constants import CENTRE_X_MAX, CENTRE_X_MIN, CENTRE_Y_MAX, CENTRE_Y_MIN, PUCK_RADIUS
    from physlearn.world.layout import HELD, POS, puck_view

    pos = np.concatenate([puck_view(inputs)[..., POS], targets.reshape(len(targets), 1, -1, 4)[..., :2]], axis=1)
    low = np.array([CENTRE_X_MIN, CENTRE_Y_MIN]) + FREE_FLIGHT_MARGIN
    high = np.array([CENTRE_X_MAX, CENTRE_Y_MAX]) - FREE_FLIGHT_MARGIN
    clear_of_walls = ((pos >= low) & (pos <= high)).all(axis=(1, 2, 3))
    i, j = np.triu_indices(pos.shape[2], 1)
    gaps = np.linalg.norm(pos[:, :, i] - pos[:, :, j], axis=-1)
    clear_of_pucks = (gaps > 2 * PUCK_RADIUS + FREE_FLIGHT_MARGIN).all(axis=(1, 2))
    nothing_held = ~inputs[..., HELD].any(axis=(1, 2))
    return clear_of_walls & clear_of_pucks & nothing_held


class ActiveTrainer:
    """One method in one world: predictor, (for RQN methods) learner and replay, runner, curve."""

    def __init__(self, config: ActiveConfig, run=None, resume_from: str | Path | None = None):
        from physlearn.agents.dqn import DQNLearner
        from physlearn.agents.epsilon import EpsilonSchedule
        from physlearn.distributed.params import ParameterStore
        from physlearn.models.predictor import model_from_checkpoint
        from physlearn.replay import FrameReplay
        from physlearn.runs import load_checkpoint
        from physlearn.world.setups import WorldSetup

        torch.set_num_threads(config.threads)
        torch.manual_seed(config.seed)
        self.config = config
        self.run = run
        WorldSetup.parse(config.setup, "setup")
        if config.method == "separate" and config.intrinsic.kind == "loss_drop":
            raise InputError("intrinsic.kind", "the separate framework rewards the frozen predictor's loss: set intrinsic.kind=loss (or auto)")
        #: The intrinsic reward with ``auto`` resolved to the method's own signal.
        self.intrinsic = dataclasses.replace(config.intrinsic, kind=_OWN_SIGNAL.get(config.method, "loss_drop")) if config.intrinsic.kind == "auto" else config.intrinsic
        if not config.predictor.checkpoint:
            raise InputError("predictor.checkpoint", "is required: a pre-trained predictor (physlearn predictor pretrain)")
        tensors, meta = load_checkpoint(config.predictor.checkpoint)
        model, weights = model_from_checkpoint(config.predictor.checkpoint, tensors, meta)
        self.predictor = OnlinePredictor(model, weights, config.predictor.lr, config.predictor.batch_size, seed=config.seed)
        self.uses_agent = _POLICY[config.method] == "rqn"
        a = config.agent
        self.learner = DQNLearner(a.hidden, a.gamma, a.lr, a.target_update_every, a.double, a.huber, a.grad_clip, seed=config.seed) if self.uses_agent else None
        if self.learner is not None and config.agent_checkpoint:
            from physlearn.agents.dqn import load_learner_checkpoint

            load_learner_checkpoint(self.learner, config.agent_checkpoint, a.hidden)
        e = config.epsilon
        self.schedule = EpsilonSchedule(e.start, e.decay, e.every_episodes, e.floor)
        self.replay = FrameReplay(config.replay_capacity, seed=config.seed) if self.uses_agent else None
        self.counters: dict[str, Any] = {
            "frames": 0,  # fresh frames of experience the predictor trained on
            "agent_frames": 0,  # frames played only to train the agent (separate framework)
            "actions": 0,
            "episodes": 0,
            "epsilon_episodes_offset": 0,
            "updates": 0,
            "chunks": 0,
            "version": 0,
            "loops": 0,
            "phase": "agent" if config.method == "separate" else "play",
            "phase_progress": 0,
            "seconds": 0.0,
            "restarts_of_epsilon": 0,
        }
        self.curve: dict[str, list] = {"frames": [], "test_loss": [], "free_flight_loss": []}
        if resume_from is not None:
            self._load(resume_from)
        test_dir = Path(run.root if run is not None else config.run_dir) / "world_test"
        self.test_samples, self.test_index, self.free_index = world_test_set(config, test_dir)
        self.store = ParameterStore(use_ray=not config.serial)
        if self.learner is not None:
            self.store.version = self.counters["version"] - 1
            self.store.publish(self.learner.get_weights())
        r = config.rollout
        kwargs = {
            "n_worlds": r.worlds_per_worker,
            "seed": config.seed + 1000 * self.counters["chunks"],
            "hidden": a.hidden,
            "max_episode_actions": r.episode_actions,
            "policy": _POLICY[config.method],
            "setup": list(config.setup),
            "end_on_catch": False,
            "stagger_episodes": True,
        }
        if config.serial:
            from physlearn.distributed.runner import SerialRunner

            self.runner = SerialRunner(r.workers, kwargs)
        else:
            from physlearn.distributed.runner import RayRunner, init_ray

            init_ray(r.num_cpus, r.address)
            self.runner = RayRunner(r.workers, kwargs, r.max_restarts, latest=self.store.latest)
        self._last_obs: dict[Any, np.ndarray] = {}
        self._low_intrinsic_chunks = 0
        #: RQN updates due (replay_ratio sampled transitions per action), carried between chunks.
        self._updates_owed = 0.0

    # -- checkpoints ----------------------------------------------------------------------

    def _load(self, path) -> None:
        from physlearn.runs import load_checkpoint

        tensors, meta = load_checkpoint(path)
        if meta.get("kind") != CHECKPOINT_KIND or "predictor" not in tensors:
            raise InputError(str(path), f"is not an active-learning checkpoint (kind {meta.get('kind')!r})")
        if meta.get("method") != self.config.method:
            raise InputError(str(path), f"was written by method {meta.get('method')!r}, the config asks for {self.config.method!r}")
        try:
            self.predictor.set_state(tensors["predictor"])
            if self.learner is not None:
                self.learner.set_state(tensors["learner"])
        except (RuntimeError, KeyError, ValueError) as exc:
            raise InputError(str(path), f"does not match the networks of this config ({type(exc).__name__})") from None
        self.counters.update(meta["counters"])
        self.curve = meta["curve"]
        if self.learner is not None:
            self.learner.updates = int(self.counters["updates"])

    def save(self, name: str = "latest") -> Path | None:
        if self.run is None:
            return None
        self.counters["version"] = self.store.version + 1
        tensors = {"predictor": self.predictor.get_state()}
        if self.learner is not None:
            tensors["learner"] = self.learner.get_state()
        meta = {
            "step": int(self.counters["frames"] + self.counters["agent_frames"]),
            "kind": CHECKPOINT_KIND,
            "method": self.config.method,
            "config": config_to_dict(self.config),
            "counters": dict(self.counters),
            "curve": self.curve,
        }
        path = self.run.save_checkpoint(name, tensors, meta)
        self._write_curve()
        return path

    def _write_curve(self) -> None:
        if self.run is None:
            return
        record = {"method": self.config.method, "world": list(self.config.setup), "seed": self.config.seed, **self.curve}
        tmp = Path(self.run.root) / (CURVE_FILE + ".tmp")
        tmp.write_text(json.dumps(record))
        tmp.replace(Path(self.run.root) / CURVE_FILE)

    # -- pieces of the loop ---------------------------------------------------------------

    def epsilon(self) -> float:
        if self.config.method == "separate" and self.counters["phase"] == "play":
            return self.config.separate.play_epsilon
        return self.schedule.value(self.counters["episodes"] - self.counters["epsilon_episodes_offset"])

    def test_loss(self, index: np.ndarray | None = None) -> float:
        from physlearn.training.predictor import evaluate_loss

        return evaluate_loss(self.predictor.model, self.test_samples, self.test_index if index is None else index, self.predictor.weights)

    def _evaluate(self) -> None:
        self.curve["frames"].append(int(self.counters["frames"]))
        self.curve["test_loss"].append(self.test_loss())
        self.curve["free_flight_loss"].append(self.test_loss(self.free_index) if len(self.free_index) else float("nan"))
        if self.run is not None:
            self.run.log(self.counters["frames"], {"predictor/test_loss": self.curve["test_loss"][-1], "predictor/test_loss_free_flight": self.curve["free_flight_loss"][-1]})
        self._write_curve()

    def _windows(self, chunk: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        stream = (chunk["worker"], chunk["incarnation"])
        if chunk.get("initial_obs") is not None:
            self._last_obs[stream] = chunk["initial_obs"]
        previous = self._last_obs[stream]
        self._last_obs[stream] = chunk["next_obs"][-1]
        return action_windows(previous, chunk["next_obs"], chunk["transition"])

    def process(self, chunk: dict) -> dict[str, float]:
        """Everything the learner does with one chunk; returns metrics for the log window."""
        phase = self.counters["phase"]
        trains_predictor = phase == "play"
        inputs, targets, owner = self._windows(chunk)
        metrics: dict[str, float] = {}
        n_frames = len(inputs)
        if trains_predictor:
            measure = self.config.method == "concurrent" and self.intrinsic.kind == "loss_drop"
            before, after = self.predictor.train(inputs, targets, measure=measure)
            self.counters["frames"] += n_frames
            metrics["predictor/train_loss"] = float(before.mean()) if n_frames else float("nan")
        else:
            before, after = self.predictor.losses(inputs, targets), None
            self.counters["agent_frames"] += n_frames
        if self.counters["phase"] == "agent" or self.config.method == "concurrent":
            intrinsic = intrinsic_rewards(self.intrinsic, before, after, owner, chunk["next_obs"])
            chunk["rewards"] = chunk["rewards"] + intrinsic.astype(np.float32) * chunk["transition"]
            metrics["agent/intrinsic_reward"] = float(intrinsic[chunk["transition"]].mean()) if chunk["transition"].any() else 0.0
        trains_agent = self.uses_agent and (self.config.method == "concurrent" or phase == "agent")
        if self.replay is not None:
            self.replay.add_chunk((chunk["worker"], chunk["incarnation"]), chunk)
        if trains_agent:
            metrics.update(self._train_agent(int(chunk["transition"].sum())))
        self.counters["actions"] += int(chunk["transition"].sum())
        self.counters["episodes"] += len(chunk["episodes"])
        self.counters["chunks"] += 1
        self._advance_phase(n_frames)
        self._maybe_restart_epsilon(metrics.get("agent/intrinsic_reward"))
        return metrics

    def _train_agent(self, n_actions: int) -> dict[str, float]:
        cfg = self.config
        if self.replay.transitions_added < cfg.learn_start:
            return {}
        self._updates_owed += n_actions * cfg.replay_ratio / cfg.agent.batch_size
        td = []
        while self._updates_owed >= 1:
            td.append(self.learner.step(self.replay.sample(cfg.agent.batch_size))["agent/td_loss"])
            self._updates_owed -= 1
            self.counters["updates"] += 1
            if self.counters["updates"] % cfg.publish_every == 0:
                self.store.publish(self.learner.get_weights())
        return {"agent/td_loss": float(np.mean(td))} if td else {}

    def _advance_phase(self, n_frames: int) -> None:
        """The separate framework alternates agent training and recording loops."""
        if self.config.method != "separate":
            return
        s = self.config.separate
        if self.counters["phase"] == "agent":
            self.counters["phase_progress"] += n_frames // FRAMES_PER_ACTION
            if self.counters["phase_progress"] >= s.agent_actions_per_loop:
                self.store.publish(self.learner.get_weights())
                self.counters.update(phase="play", phase_progress=0)
        else:
            self.counters["phase_progress"] += n_frames
            if self.counters["phase_progress"] >= s.frames_per_loop:
                self.counters["loops"] += 1
                self.counters["epsilon_episodes_offset"] = self.counters["episodes"]  # each loop explores afresh
                self.counters.update(phase="agent", phase_progress=0)

    def _maybe_restart_epsilon(self, intrinsic: float | None) -> None:
        r = self.config.epsilon_restart
        if r.below <= 0 or intrinsic is None or self.config.method != "concurrent":
            return
        self._low_intrinsic_chunks = self._low_intrinsic_chunks + 1 if intrinsic < r.below else 0
        if self._low_intrinsic_chunks >= r.patience_chunks and self.epsilon() < r.to:
            # Restart the schedule at `to`: shift the episode count back to where it gave `to`.
            e = self.config.epsilon
            steps = int(np.ceil(np.log(max(r.to, 1e-9) / e.start) / np.log(e.decay))) if e.decay < 1 and r.to < e.start else 0
            self.counters["epsilon_episodes_offset"] = self.counters["episodes"] - steps * e.every_episodes
            self.counters["restarts_of_epsilon"] += 1
            self._low_intrinsic_chunks = 0

    # -- the loop -------------------------------------------------------------------------

    def train(self, stop=None, progress: Callable[["ActiveTrainer"], None] | None = None) -> dict:
        cfg = self.config
        r = cfg.rollout
        began = time.perf_counter()
        seconds0 = self.counters["seconds"]
        last_log = last_ckpt = began
        if not self.curve["frames"]:
            self._evaluate()
        next_eval = self.curve["frames"][-1] + cfg.eval_every
        window: dict[str, list] = {}
        frames_window = 0
        lag: list[int] = []
        for w in range(r.workers):
            self.runner.submit(w, r.chunk_actions, self.epsilon(), *self.store.latest())
        reason = "budget"
        while True:
            chunk = self.runner.collect()
            lag.append(self.store.version - chunk["version"])
            frames_window += chunk["actions"].size * FRAMES_PER_ACTION
            for key, value in self.process(chunk).items():
                window.setdefault(key, []).append(value)
            done = self.counters["frames"] >= cfg.frames
            if stop:
                reason = "stopped"
            if not done and not stop:
                self.runner.submit(chunk["worker"], r.chunk_actions, self.epsilon(), *self.store.latest())
            while self.counters["frames"] >= next_eval and next_eval <= cfg.frames:
                self._evaluate()
                next_eval += cfg.eval_every
            now = time.perf_counter()
            self.counters["seconds"] = seconds0 + now - began
            if progress is not None:
                progress(self)
            if self.run is not None and now - last_log >= cfg.log_every_s:
                self._log(window, frames_window, lag, now - last_log)
                window, frames_window, lag, last_log = {}, 0, [], now
            if self.run is not None and cfg.checkpoint_every_s > 0 and now - last_ckpt >= cfg.checkpoint_every_s:
                self.save()
                last_ckpt = now
            if self.runner.pending() == 0:
                break
        if self.counters["frames"] >= cfg.frames and self.curve["frames"][-1] < self.counters["frames"]:
            self._evaluate()
        if self.run is not None:
            self._log(window, frames_window, lag, time.perf_counter() - last_log)
        self.save()
        self.runner.shutdown()
        return {"reason": reason, "final_test_loss": self.curve["test_loss"][-1], "curve": self.curve, **self.counters, "restarts": self.runner.restarts}

    def _log(self, window: dict[str, list], frames: int, lag: list[int], seconds: float) -> None:
        seconds = max(seconds, 1e-9)
        metrics = {key: float(np.nanmean(values)) for key, values in window.items() if values}
        metrics.update(
            {
                "perf/env_frames_per_s": frames / seconds,
                "predictor/frames": self.counters["frames"],
                "agent/epsilon": self.epsilon() if self.uses_agent else None,
                "agent/updates": self.counters["updates"],
                "rollout/policy_lag": float(np.mean(lag)) if lag else None,
                "rollout/worker_restarts": self.runner.restarts,
            }
        )
        self.run.log(self.counters["frames"] + self.counters["agent_frames"], metrics)
