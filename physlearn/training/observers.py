"""What a caller sees of a training run as it goes: observers that the trainer calls at named moments.

A caller that wants to watch a run (a figure's protocol logging its agent phase's rewards, a benchmark timing the
steady state, a test checking the rewards it gave) passes observers to the trainer instead of patching its methods
or reaching into its loop. An observer subclasses :class:`TrainingObserver` and overrides the hooks it needs; every
hook does nothing by default, so adding a hook breaks no observer (Stable-Baselines3's callbacks, Sample
Factory's observers). Hooks fire in the learner's thread, in this order per chunk:

* :meth:`~TrainingObserver.on_rewards` once a chunk of a rewarded phase has its intrinsic rewards added;
* :meth:`~TrainingObserver.on_phase_end` when a phase of the method's cycle ends (its record where it has one);
* :meth:`~TrainingObserver.on_chunk` after the chunk is processed, with the metrics it gave the log;

and, outside the chunk order, :meth:`~TrainingObserver.on_probe` when the agent's intrinsic return is measured on
the probe worlds and :meth:`~TrainingObserver.on_eval` after each evaluation on the world's test set. An observer
that wants the run to end asks the trainer (``trainer.request_stop(reason)``); it ends after the current chunk.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np

from physlearn.distributed.workers import Chunk
from physlearn.methods import Phase


class TrainingObserver:
    """Hooks a trainer fires (module doc); override the ones you need. ``trainer`` is the trainer firing it."""

    def on_rewards(self, trainer: Any, phase: Phase, chunk: Chunk, intrinsic: np.ndarray) -> None:
        """A rewarded phase's chunk got its rewards: ``intrinsic`` (T, M) is the intrinsic reward of each action
        (meaningful where ``chunk.transition``), ``chunk.rewards`` the total the agent is trained on."""

    def on_phase_end(self, trainer: Any, phase: Phase, record: dict[str, float] | None) -> None:
        """``phase`` ended; ``record`` is its line of ``intrinsic_by_loop`` where it was an intrinsically rewarded
        agent phase (:class:`~physlearn.training.phases.PhaseIntrinsic`'s quarter means, the probe returns), else
        None."""

    def on_probe(self, trainer: Any, when: str, probe: Any) -> None:
        """The agent's intrinsic return was measured on the probe worlds, ``when`` ``"before"`` or ``"after"`` its
        phase (a :class:`~physlearn.training.intrinsic_return.Probe`)."""

    def on_eval(self, trainer: Any, frames: int, curve: dict[str, Any]) -> None:
        """An evaluation on the world's test set was appended to ``curve`` at ``frames`` frames of experience."""

    def on_chunk(self, trainer: Any, chunk: Chunk, metrics: dict[str, float]) -> None:
        """The trainer processed ``chunk``; ``metrics`` is what it gave the log window."""


class Observers:
    """The observers of one run, fired in the order given."""

    def __init__(self, observers: Iterable[TrainingObserver] = ()):
        self.observers = list(observers)

    def add(self, observer: TrainingObserver) -> None:
        self.observers.append(observer)

    def fire(self, hook: str, *args: Any) -> None:
        for observer in self.observers:
            getattr(observer, hook)(*args)

    def __bool__(self) -> bool:
        return bool(self.observers)
