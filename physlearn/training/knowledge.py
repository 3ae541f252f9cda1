"""What a unit's play reveals about its world: the ideal observer scores a bounded sample of the played frames.

The unit follows ``knowledge.worlds`` world instances (the first worlds of the first rollout streams it
hears from) and keeps up to ``knowledge.max_frames`` of each one's frames of experience, cut into trials where a
world restarts. At every evaluation point of the learning curve the observer
(:class:`~physlearn.observer.play.TrialsObserver`, one per followed world, all trials of the world's fixed
setup adding their evidence) takes the frames kept since the last point and is judged against the true
setup: the curve's knowledge columns are the means over the followed worlds of the posterior's entropy, the
probability of the true setup, the share of the six pair questions its marginals answer right and whether it
names the heavy puck. At the end the kept trials are coded into Bramley et al.'s strategies
(:func:`~physlearn.observer.strategies.tally`).

Cost, bounded by config: the observer replays ``worlds x max_frames`` frames under ``hypotheses`` setups in
all (the comparison's default 2 x 1,800 x 3,645, about 13 million hypothesis-frames: see the README for the
seconds on this machine), spread over the unit's evaluations. At 0 frames the posterior is the uniform prior (entropy
log 3,645 = 8.2 nats) and a tied marginal's answer is its first value (repel; heavy A).

A resumed unit follows its worlds afresh from the resume on (the kept frames are not checkpointed).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from physlearn.config import option
from physlearn.distributed.workers import Chunk
from physlearn.observer.config import ObserverConfig
from physlearn.observer.play import TrialsObserver, hypothesis_sample
from physlearn.observer.strategies import tally
from physlearn.world.setups import WorldSetup

#: The curve columns this module adds, in order.
KNOWLEDGE_COLUMNS = ("entropy", "p_true", "force_accuracy", "mass_accuracy")


@dataclass
class KnowledgeConfig:
    """How much of a unit's play the ideal observer scores (0 worlds: none)."""

    worlds: int = option(
        0,
        "world instances whose play the observer follows (0: no knowledge columns; the comparison: 2)",
        min=0,
        max=256,  # each follows all 3,645 setups in a batched space of its own
    )
    max_frames: int = option(1800, "frames of each followed world scored at most (1,800: one trial)", min=1)
    hypotheses: int = option(
        0, "setups the observer weighs, the true one included (a uniform sample; 0: all 3,645)", min=0, max=3645
    )
    observer: ObserverConfig = option(ObserverConfig(), "the ideal observer (segment length, perceptual noise)")


class KnowledgeTracker:
    """The followed worlds' kept frames and their observers (see the module doc)."""

    def __init__(self, config: KnowledgeConfig, truth: WorldSetup):
        self.config = config
        self.truth = truth
        self.space = hypothesis_sample(truth, config.hypotheses, config.observer.seed)
        #: (stream, world index) of every followed world, in the order they were chosen.
        self.followed: list[tuple[tuple[int, int], int]] = []
        self.trials: dict[tuple[tuple[int, int], int], list[list[np.ndarray]]] = {}
        self.kept: dict[tuple[tuple[int, int], int], int] = {}
        self.pending: dict[tuple[tuple[int, int], int], list[tuple[bool, np.ndarray]]] = {}
        self.observers: dict[tuple[tuple[int, int], int], TrialsObserver] = {}

    @property
    def enabled(self) -> bool:
        return self.config.worlds > 0

    def _follow_new(self, chunk: Chunk) -> None:
        """Follow this chunk's worlds until ``knowledge.worlds`` are followed.

        A stream's first chunk brings its worlds' start observations, which open their first trials. A world first
        met later (the separate framework's play phases start after agent phases, whose frames are no experience and
        never reach the tracker) opens its first kept trial at this chunk's first frame instead.
        """
        for m in range(chunk.frames.shape[1]):
            if len(self.followed) >= self.config.worlds:
                return
            key = (chunk.stream, m)
            if key in self.kept:
                continue
            self.followed.append(key)
            self.trials[key] = []
            self.kept[key] = 0
            self.pending[key] = []
            self.observers[key] = TrialsObserver(self.config.observer, self.space)
            if chunk.initial_obs is not None:
                self._keep(key, True, chunk.initial_obs[m])

    def _keep(self, key, new_trial: bool, frames: np.ndarray) -> None:
        room = self.config.max_frames - self.kept[key]
        if room <= 0:
            return
        frames = np.array(frames[:room], dtype=np.float64)
        if new_trial or not self.trials[key]:
            self.trials[key].append([])
        self.trials[key][-1].append(frames)
        self.pending[key].append((new_trial, frames))
        self.kept[key] += len(frames)

    def watch(self, chunk: Chunk) -> None:
        """Keep the followed worlds' frames of one chunk of experience (and start following new worlds)."""
        if not self.enabled:
            return
        self._follow_new(chunk)
        for key in self.followed:
            stream, m = key
            if stream != chunk.stream:
                continue
            for t in range(chunk.n_steps):
                self._keep(key, not bool(chunk.transition[t, m]), chunk.frames[t, m])

    def score(self) -> dict[str, float]:
        """The knowledge columns now (means over followed worlds; the prior's values before any frame)."""
        judged = []
        for key in self.followed:
            observer = self.observers[key]
            for new_trial, frames in self.pending[key]:
                if new_trial:
                    observer.new_trial()
                observer.observe(frames)
            self.pending[key] = []
            judged.append(observer.judge(self.truth))
        if not judged:
            judged = [TrialsObserver(self.config.observer, self.space).judge(self.truth)]
        return {
            "entropy": float(np.mean([j.entropy for j in judged])),
            "p_true": float(np.mean([j.p_true for j in judged])),
            "force_accuracy": float(np.mean([j.force_correct.mean() for j in judged])),
            "mass_accuracy": float(np.mean([j.mass_correct for j in judged])),
        }

    def kept_trials(self) -> list[np.ndarray]:
        """Every kept trial (T, 22) of every followed world."""
        return [np.concatenate(trial) for key in self.followed for trial in self.trials[key] if trial]

    def strategies(self) -> dict:
        """Bramley's codes of every control period in the kept trials (:func:`~physlearn.observer.strategies.tally`)."""
        return tally(self.kept_trials())
