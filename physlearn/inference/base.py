"""The one interface of world inference, and the judgements it gives.

A :class:`WorldInference` follows one world: ``reset()`` forgets it, ``observe(frames)`` takes the world's next
frames (n, 22) in order (any chunking: one action's 5 frames for a reward, or a trial's first 240 for a measure),
``z`` is the current estimate of the world latent (10,) (:mod:`physlearn.models.world_latent`), ``uncertainty()``
how much is left unknown (lower: knows more; each implementation says in what units), and ``judgement()`` the
answers to Bramley et al.'s questions: per pair attract / none / repel, which puck is heavy (or none), with how
probable the reader holds each answer where it has a posterior, so that a judgement can be scored by the log
probability it gives the truth (a finer measure than right or wrong: a reader that moved from a third to a half on
the true answer has learnt something that accuracy sees only when the answer flips).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from physlearn.models.world_latent import judgements_from_latent
from physlearn.observer.hypotheses import N_FORCE_VALUES, N_HEAVY_VALUES, setup_codes
from physlearn.world.setups import WorldSetup

#: The least probability a judgement's log score gives the true answer: a reader sure of a wrong answer would
#: otherwise score minus infinity and swamp a mean over worlds. log(1e-4) is -9.2 nats, about 8 times the uniform
#: prior's log score on a pair question (log 1/3 = -1.10).
LOG_SCORE_FLOOR = 1e-4


@dataclass(frozen=True)
class WorldJudgement:
    """Answers to the people's questions: ``force_codes`` (6,) index ``STRENGTH_VALUES`` (0 repel, 1 none,
    2 attract) in the setup's pair order; ``heavy_code`` indexes ``HEAVY_CHOICES`` (A, B, C, D, same).

    ``force_marginals`` (6, 3) and ``heavy_marginal`` (5,), in the same orders, are the reader's probabilities of
    each answer where it has a posterior; a reader with a point estimate only (z read as answers) leaves them None
    and is taken as sure of its answers (:meth:`answer_probabilities`).

    A reader of several perceivers (independent perceptual noise on the same frames,
    :attr:`~physlearn.inference.config.SegmentConfig.perceivers`) gives each perceiver's answers, a leading axis K
    on every field (``force_codes`` (K, 6), ``heavy_code`` (K,), the marginals (K, 6, 3) and (K, 5)); every score
    is then the mean of the perceivers' scores, as people's accuracy is the mean over participants."""

    force_codes: np.ndarray
    heavy_code: int | np.ndarray
    force_marginals: np.ndarray | None = None
    heavy_marginal: np.ndarray | None = None

    @classmethod
    def from_latent(cls, z: np.ndarray) -> WorldJudgement:
        """The answers z reads as (:func:`physlearn.models.world_latent.judgements_from_latent`)."""
        force_codes, heavy = judgements_from_latent(z)
        return cls(force_codes, heavy)

    def score(self, truth: WorldSetup) -> tuple[float, float]:
        """The share of the six pair questions answered right, and whether the heavy puck is (1 or 0); over
        perceivers, the means of both."""
        force_codes, heavy = setup_codes(truth)
        return float(np.mean(self.force_codes == force_codes)), float(np.mean(self.heavy_code == heavy))

    def pair_right(self, truth: WorldSetup, pair: int) -> float:
        """Whether pair ``pair``'s question is answered right (1 or 0); over perceivers, the share right."""
        return float(np.mean(np.asarray(self.force_codes)[..., pair] == setup_codes(truth)[0][pair]))

    def answer_probabilities(self) -> tuple[np.ndarray, np.ndarray]:
        """Each pair's answer probabilities (6, 3) and the heavy puck's (5,): the marginals, or for a point
        estimate its answers with probability one."""
        if self.force_marginals is not None and self.heavy_marginal is not None:
            return np.asarray(self.force_marginals, dtype=float), np.asarray(self.heavy_marginal, dtype=float)
        forces = np.eye(N_FORCE_VALUES)[np.asarray(self.force_codes, dtype=np.int64)]
        return forces, np.eye(N_HEAVY_VALUES)[np.asarray(self.heavy_code, dtype=np.int64)]

    def log_scores(self, truth: WorldSetup) -> tuple[np.ndarray, float]:
        """The log probability (nats, at least ``log(LOG_SCORE_FLOOR)``) given the true answer of each pair
        question (6,) and of the heavy question: the log score, higher is better, 0 for sure and right; over
        perceivers, the means of theirs."""
        force_codes, heavy = setup_codes(truth)
        forces, heavies = self.answer_probabilities()
        pairs = np.log(np.maximum(forces[..., np.arange(len(force_codes)), force_codes], LOG_SCORE_FLOOR))
        heavy_log = np.log(np.maximum(heavies[..., heavy], LOG_SCORE_FLOOR))
        return pairs.reshape(-1, len(force_codes)).mean(axis=0), float(np.mean(heavy_log))


@runtime_checkable
class WorldInference(Protocol):
    """What the frames of one world so far say about it."""

    #: Frames observed since the last reset.
    frames_seen: int

    def reset(self) -> None:
        """Forget the world: back to the prior (and, where the network adapts, to the pre-trained network)."""

    def observe(self, frames: np.ndarray) -> None:
        """Take the world's next frames (n, 22), in order."""

    @property
    def z(self) -> np.ndarray:
        """The estimate of the world latent (10,), float32."""

    def uncertainty(self) -> float:
        """How much is left unknown (lower: knows more)."""

    def judgement(self) -> WorldJudgement:
        """The answers to the pair and mass questions."""
