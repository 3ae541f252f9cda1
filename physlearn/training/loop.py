"""The one actor-learner loop that catch pre-training and every active-learning method run on.

:class:`ActorLearnerLoop` owns the parts that do not depend on what is learnt: the runner (rollout
workers in this process, or Ray actors: :mod:`physlearn.distributed.runner`), the parameter store
(versioned weights, :mod:`physlearn.distributed.params`), submit/collect with one chunk in flight
per worker, policy lag, the run counters (:class:`RunCounters`) and counted hooks (Sample
Factory's periodic callbacks): a metrics line every ``log_every`` actions, a checkpoint every
``checkpoint_every`` actions, and whatever the program adds (active learning's evaluations every
``eval_every`` frames). Wall time is only an optional cap (``log_every_s``, ``checkpoint_every_s``).

What is learnt comes from a *program* (:class:`LoopProgram`: :class:`~physlearn.training.catch.CatchTrainer`,
:class:`~physlearn.training.active.ActiveTrainer`): its ``process(chunk)`` consumes each chunk and
returns metrics, ``epsilon()`` is sent with each request, ``budget_reached()`` ends the run and
``save()`` writes a checkpoint. Every program logs the same ``perf/`` and ``rollout/`` tags and the
``agent/`` ones of its RQN trainer, and saves and resumes the same counters:

* ``perf/env_frames_per_s`` (frames simulated, FRAMES_PER_ACTION per action, openings included),
  ``perf/updates_per_s`` (RQN updates);
* ``rollout/policy_lag`` / ``rollout/policy_lag_max`` (learner version when a chunk arrives minus
  the version it acted with), ``rollout/chunk_actions``, ``rollout/chunk_mb``,
  ``rollout/worker_restarts``, ``rollout/version``;
* ``agent/epsilon``, ``agent/updates``, ``agent/target_copies``, ``agent/episodes`` and the means of
  the window's ``agent/td_loss`` and ``agent/q_mean``.

A checkpoint holds the counters; on resume the counters continue, the store's version continues
from the saved one, and each worker's seed moves on by the chunks already played (so a resumed run
does not replay the same worlds). Replay is not saved: a resumed run refills it before it trains.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from physlearn.agents.trainer import RQNTrainer
from physlearn.config import config_to_dict, option
from physlearn.distributed.params import ParameterStore
from physlearn.distributed.runner import RayRunner, SerialRunner, WorkerPoolConfig
from physlearn.distributed.workers import Chunk, WorkerSpec
from physlearn.envs.episodes import EpisodeEnd
from physlearn.ray_session import init_ray

#: How far apart two workers' seeds of consecutive lives are, per chunk already played.
SEED_STRIDE_PER_CHUNK = 1000


@dataclass
class LoopConfig:
    """The loop's own settings: where the workers run and how often it logs and checkpoints. Catch pre-training
    extends it; active learning holds one as its ``loop`` section (with its own defaults). The run's seed and
    directory are the run config's own."""

    serial: bool = option(False, "run the workers in this process without Ray")
    log_every: int = option(50_000, "environment actions (all worlds) between metric lines", min=1)
    log_every_s: float = option(10.0, "cap: a metric line at least this often in seconds (0: no cap)", min=0.0)
    checkpoint_every: int = option(
        0, "environment actions between checkpoints (0: by the time cap and at the end only)", min=0
    )
    checkpoint_every_s: float = option(120.0, "cap: a checkpoint at least this often in seconds (0: no cap)", min=0.0)


class CounterRecord:
    """Counters as a typed record: saved in checkpoints as a dict and continued from one."""

    def __getitem__(self, name: str) -> Any:
        """Read a counter by name (callers written against the counters dict)."""
        return getattr(self, name)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    def update_from(self, saved: dict[str, Any]) -> None:
        """Take the values of a checkpoint's counters (keys of other records are left to them)."""
        for f in dataclasses.fields(self):
            if f.name in saved:
                setattr(self, f.name, type(getattr(self, f.name))(saved[f.name]))


@dataclass
class RunCounters(CounterRecord):
    """What a run has done so far; saved in every checkpoint and continued on resume."""

    actions: int = 0  #: environment actions that were transitions, all worlds and phases
    episodes: int = 0  #: finished episodes, all worlds
    caught: int = 0  #: of them, ended by a catch
    chunks: int = 0  #: chunks collected
    updates: int = 0  #: RQN updates
    target_copies: int = 0  #: RQN target-network copies
    updates_owed: float = 0.0  #: RQN updates earned and not yet run (a fraction; with rqn_overlap, a chunk's)
    version: int = 0  #: the next weights version to publish
    seconds: float = 0.0  #: wall seconds of training


class LoopProgram(Protocol):
    """What a trainer adds to the loop (see the module doc)."""

    def epsilon(self) -> float: ...

    def process(self, chunk: Chunk) -> dict[str, float]: ...

    def budget_reached(self) -> str | None: ...

    def log_step(self) -> int: ...

    def log_metrics(self, window: LogWindow) -> dict[str, float | None]: ...

    def save(self, name: str = "latest") -> Path | None: ...

    def finish(self) -> None: ...


class LoopParts:
    """What the tests and callers reach on a program of the loop (catch or active training): the loop's counters,
    store and runner, and its agent's learner and replay (``None`` where no agent trains). The program sets
    ``self.loop`` and ``self.agent``; active learning's own counters are its ``progress``."""

    loop: ActorLearnerLoop
    agent: RQNTrainer | None

    @property
    def counters(self) -> RunCounters:
        return self.loop.counters

    @property
    def learner(self):
        return self.agent.learner if self.agent is not None else None

    @property
    def replay(self):
        return self.agent.replay if self.agent is not None else None

    @property
    def store(self):
        return self.loop.store

    @property
    def runner(self):
        return self.loop.runner


@dataclass
class Periodic:
    """A hook firing every ``every`` counts of ``count()`` (0: not by count) or ``every_s`` seconds (0: not by time)."""

    fire: Callable[[], None]
    count: Callable[[], int]
    every: int = 0
    every_s: float = 0.0
    #: The count of the first fire (default: one period after the count at the start).
    first: Callable[[], int] | None = None
    _next_count: int = 0
    _last_time: float = 0.0

    def start(self, now: float) -> None:
        """Begin counting (and timing) at ``now``."""
        self._last_time = now
        self._next_count = self.first() if self.first is not None else self.count() + self.every

    def due(self, now: float) -> bool:
        by_count = self.every > 0 and self.count() >= self._next_count
        by_time = self.every_s > 0 and now - self._last_time >= self.every_s
        return by_count or by_time

    def maybe_fire(self, now: float) -> bool:
        if not self.due(now):
            return False
        self.fire()
        self._last_time = now
        if self.every > 0:
            while self._next_count <= self.count():
                self._next_count += self.every
        return True


@dataclass
class LogWindow:
    """What happened since the last metrics line."""

    began: float
    updates_at_start: int
    env_frames: int = 0
    lag: list[int] = field(default_factory=list)
    chunk_actions: list[int] = field(default_factory=list)
    chunk_mb: list[float] = field(default_factory=list)
    episodes: list[EpisodeEnd] = field(default_factory=list)
    metrics: dict[str, list[float]] = field(default_factory=dict)

    def add_chunk(self, chunk: Chunk, lag: int) -> None:
        self.env_frames += chunk.env_frames
        self.lag.append(lag)
        self.chunk_actions.append(chunk.actions.size)
        self.chunk_mb.append(chunk.frames.nbytes / 1e6)
        self.episodes.extend(chunk.episodes)

    def add_metrics(self, metrics: dict[str, float]) -> None:
        for key, value in metrics.items():
            self.metrics.setdefault(key, []).append(value)


def _mean(values: list) -> float | None:
    return float(np.nanmean(values)) if values else None


class ActorLearnerLoop:
    """Runner, parameter store, counters and hooks; :meth:`train` drives a :class:`LoopProgram` to its budget."""

    def __init__(
        self,
        config: LoopConfig,
        pool: WorkerPoolConfig,
        seed: int,
        run=None,
        trainer: RQNTrainer | None = None,
        store: ParameterStore | None = None,
    ):
        """``seed``: the run's; each worker's seed is drawn from it (moved on by the chunks already played)."""
        self.config = config
        self.pool = pool
        self.seed = seed
        self.run = run
        self.counters = RunCounters()
        #: The trainer's weights for the workers (a builder may make it first, for the trainer to publish to).
        self.store = store if store is not None else ParameterStore(use_ray=not config.serial)
        self.trainer = trainer
        self.runner: SerialRunner | RayRunner | None = None
        #: ``on_chunk(program, chunk)`` after each chunk is processed (tests inject faults here).
        self.on_chunk: Callable[[Any, Chunk], None] | None = None
        self.extra_hooks: list[Periodic] = []

    # -- start, checkpoints ---------------------------------------------------------------

    def start_workers(self, spec: WorkerSpec) -> None:
        """Publish the trainer's weights (continuing the saved version) and start the workers of ``spec``, their seed
        moved on by the chunks already played (a resumed run does not replay the same worlds)."""
        if not self.config.serial:
            # Before the first ray.put: Ray started implicitly would replace the job's SIGINT/SIGTERM handlers.
            init_ray(self.pool.num_cpus, self.pool.address)
        if self.trainer is not None:
            self.store.version = self.counters.version - 1
            self.trainer.publish()
        spec = spec.reseeded(self.seed + SEED_STRIDE_PER_CHUNK * self.counters.chunks)
        if self.config.serial:
            self.runner = SerialRunner(self.pool.workers, spec)
        else:
            self.runner = RayRunner(self.pool.workers, spec, self.pool.max_restarts, latest=self.store.latest)

    def sync_counters(self) -> None:
        """Bring the counters kept elsewhere (the trainer's updates, the store's version) up to date."""
        self.counters.version = self.store.version + 1
        if self.trainer is not None:
            self.counters.updates = self.trainer.updates
            self.counters.target_copies = self.trainer.target_copies
            self.counters.updates_owed = self.trainer.updates_owed

    def checkpoint_meta(
        self, kind: str, step: int, config: Any, extra_counters: dict | None = None, **more: Any
    ) -> dict:
        """A checkpoint's metadata: its kind, step, config and the counters (the loop's and the program's)."""
        self.sync_counters()
        counters = {**self.counters.to_dict(), **(extra_counters or {})}
        return {"step": int(step), "kind": kind, "config": config_to_dict(config), "counters": counters, **more}

    def restore(self, saved_counters: dict, learner_state: dict | None = None) -> None:
        """Continue from a checkpoint's counters (and the trainer's learner state, if given)."""
        self.counters.update_from(saved_counters)
        if self.trainer is None:
            return
        self.trainer.updates_owed = self.counters.updates_owed
        if learner_state is not None:
            self.trainer.set_state(learner_state, self.counters.updates, self.counters.target_copies)
        else:
            self.trainer.learner.updates = self.counters.updates
            self.trainer.learner.target_copies = self.counters.target_copies

    # -- the loop -------------------------------------------------------------------------

    def train(self, program: LoopProgram, stop=None, progress: Callable[[Any], None] | None = None) -> str:
        """Collect and process chunks until the budget is reached (or ``stop``); returns the reason."""
        assert self.runner is not None, "start_workers() first"
        cfg = self.config
        c = self.counters
        began = time.perf_counter()
        seconds0 = c.seconds
        window = self._new_window(began)

        def log() -> None:
            nonlocal window
            if self.run is not None:
                self._log(program, window, time.perf_counter())
            window = self._new_window(time.perf_counter())

        hooks = [
            Periodic(log, lambda: c.actions, cfg.log_every, cfg.log_every_s),
            Periodic(lambda: program.save(), lambda: c.actions, cfg.checkpoint_every, cfg.checkpoint_every_s),
            *self.extra_hooks,
        ]
        for hook in hooks:
            hook.start(began)
        for w in range(self.pool.workers):
            self.runner.submit(w, self.pool.chunk_actions, program.epsilon(), *self.store.latest())
        reason: str | None = None
        while True:
            chunk = self.runner.collect()
            window.add_chunk(chunk, self.store.version - chunk.version)
            c.chunks += 1
            c.actions += chunk.n_transitions
            c.episodes += len(chunk.episodes)
            c.caught += sum(e.caught for e in chunk.episodes)
            window.add_metrics(program.process(chunk))
            self.sync_counters()
            if self.on_chunk is not None:
                self.on_chunk(program, chunk)
            if reason is None:
                reason = "stopped" if stop else program.budget_reached()
            if reason is None:
                self.runner.submit(chunk.worker, self.pool.chunk_actions, program.epsilon(), *self.store.latest())
            now = time.perf_counter()
            c.seconds = seconds0 + now - began
            for hook in hooks:
                hook.maybe_fire(now)
            if progress is not None:
                progress(program)
            if self.runner.pending() == 0:
                break
        program.finish()
        log()
        program.save()
        self.runner.shutdown()
        return reason or "budget"

    def _new_window(self, now: float) -> LogWindow:
        return LogWindow(began=now, updates_at_start=self.trainer.updates if self.trainer is not None else 0)

    def _log(self, program: LoopProgram, w: LogWindow, now: float) -> None:
        seconds = max(now - w.began, 1e-9)
        updates = (self.trainer.updates if self.trainer is not None else 0) - w.updates_at_start
        metrics: dict[str, float | None] = {key: _mean(values) for key, values in w.metrics.items()}
        metrics.update(
            {
                "agent/epsilon": program.epsilon() if self.trainer is not None else None,
                "agent/updates": self.counters.updates,
                "agent/target_copies": self.counters.target_copies,
                "agent/episodes": self.counters.episodes,
                "perf/env_frames_per_s": w.env_frames / seconds,
                "perf/updates_per_s": updates / seconds,
                "rollout/policy_lag": _mean(w.lag),
                "rollout/policy_lag_max": float(np.max(w.lag)) if w.lag else None,
                "rollout/chunk_actions": _mean(w.chunk_actions),
                "rollout/chunk_mb": _mean(w.chunk_mb),
                "rollout/worker_restarts": self.runner.restarts if self.runner is not None else 0,
                "rollout/version": self.store.version,
            }
        )
        metrics.update(program.log_metrics(w))
        self.run.log(program.log_step(), metrics)
