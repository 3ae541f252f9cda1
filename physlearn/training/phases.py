"""The phase machine of a method's cycle (the separate framework's loops), and active learning's own counters."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from physlearn.methods import MethodSpec, Phase
from physlearn.training.loop import CounterRecord


@dataclass
class ActiveCounters(CounterRecord):
    """Active learning's counters beside the loop's (:class:`~physlearn.training.loop.RunCounters`)."""

    frames: int = 0  #: fresh frames of experience the predictor trained on (the budget's unit)
    agent_frames: int = 0  #: frames played only to train the agent (phases where the predictor is frozen)
    agent_actions: int = 0  #: actions (transitions, all worlds) of phases where the RQN trains: its training budget
    loops: int = 0  #: completed cycles of the method's phases
    phase: str = ""  #: the current phase's name
    phase_progress: int = 0  #: frames into the current phase
    epsilon_episodes_offset: int = 0  #: finished episodes at which the exploration schedule (re)started
    epsilon_restarts: int = 0  #: chapter 7's epsilon restarts


class PhaseCycle:
    """Where a method is in its cycle of phases; :meth:`advance` moves it on by a chunk's frames."""

    def __init__(self, spec: MethodSpec, separate_config: Any, counters: ActiveCounters):
        self.phases = spec.phases
        self.lengths = [phase.length(separate_config) if phase.length is not None else None for phase in spec.phases]
        self.counters = counters
        if not counters.phase:
            counters.phase = self.phases[0].name

    @property
    def index(self) -> int:
        return [phase.name for phase in self.phases].index(self.counters.phase)

    @property
    def current(self) -> Phase:
        return self.phases[self.index]

    def advance(self, n_frames: int) -> tuple[Phase | None, bool]:
        """Count ``n_frames`` into the current phase; returns (the phase that ended or None, whether a loop did)."""
        index = self.index
        length = self.lengths[index]
        if length is None:
            return None, False
        self.counters.phase_progress += n_frames
        if self.counters.phase_progress < length:
            return None, False
        ended = self.phases[index]
        following = (index + 1) % len(self.phases)
        self.counters.phase = self.phases[following].name
        self.counters.phase_progress = 0
        loop_ended = following == 0
        if loop_ended:
            self.counters.loops += 1
        return ended, loop_ended


#: Share of a phase's chunks at its start and at its end whose intrinsic reward is compared.
RETURN_QUARTER = 0.25


@dataclass
class PhaseIntrinsic:
    """The intrinsic reward per action through one agent-training phase, chunk by chunk (the separate framework's
    agent phase: a frozen predictor, so a reward that rises means the agent learnt to find what it predicts badly).
    """

    sums: list[float] = field(default_factory=list)
    counts: list[int] = field(default_factory=list)

    def add(self, rewards: np.ndarray) -> None:
        """One chunk's intrinsic rewards of its transitions."""
        self.sums.append(float(np.sum(rewards)))
        self.counts.append(int(np.size(rewards)))

    def _mean(self, chunks: slice) -> float:
        count = sum(self.counts[chunks])
        return sum(self.sums[chunks]) / count if count else float("nan")

    def record(self, loop: int, updates: int) -> dict[str, float]:
        """Mean intrinsic reward per action over the phase's first and last quarter of chunks, and the whole phase."""
        n = max(1, round(len(self.sums) * RETURN_QUARTER))
        start, end = self._mean(slice(0, n)), self._mean(slice(len(self.sums) - n, None))
        return {
            "loop": loop,
            "start": start,
            "end": end,
            "rise": end - start,
            "mean": self._mean(slice(None)),
            "actions": sum(self.counts),
            "rqn_updates": updates,
        }
