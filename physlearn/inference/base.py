"""The one interface of world inference, and the judgements it gives.

A :class:`WorldInference` follows one world: ``reset()`` forgets it, ``observe(frames)`` takes the world's next
frames (n, 22) in order (any chunking: one action's 5 frames for a reward, or a trial's first 240 for a measure),
``z`` is the current estimate of the world latent (10,) (:mod:`physlearn.models.world_latent`), ``uncertainty()``
how much is left unknown (lower: knows more; each implementation says in what units), and ``judgement()`` the
answers to Bramley et al.'s questions: per pair attract / none / repel, which puck is heavy (or none).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from physlearn.models.world_latent import judgements_from_latent
from physlearn.observer.hypotheses import setup_codes
from physlearn.world.setups import WorldSetup


@dataclass(frozen=True)
class WorldJudgement:
    """Answers to the people's questions: ``force_codes`` (6,) index ``STRENGTH_VALUES`` (0 repel, 1 none,
    2 attract) in the setup's pair order; ``heavy_code`` indexes ``HEAVY_CHOICES`` (A, B, C, D, same)."""

    force_codes: np.ndarray
    heavy_code: int

    @classmethod
    def from_latent(cls, z: np.ndarray) -> WorldJudgement:
        """The answers z reads as (:func:`physlearn.models.world_latent.judgements_from_latent`)."""
        force_codes, heavy = judgements_from_latent(z)
        return cls(force_codes, heavy)

    def score(self, truth: WorldSetup) -> tuple[float, bool]:
        """The share of the six pair questions answered right, and whether the heavy puck is."""
        force_codes, heavy = setup_codes(truth)
        return float(np.mean(self.force_codes == force_codes)), bool(self.heavy_code == heavy)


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
