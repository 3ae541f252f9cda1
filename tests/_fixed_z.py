"""A world inference that always answers one z, for tests of what reads an inference (units, the judge)."""

from __future__ import annotations

import numpy as np

from physlearn.inference.base import WorldJudgement


class FixedZInference:
    """A WorldInference that always answers ``z``, recording the frames seen at each judgement."""

    def __init__(self, z: np.ndarray):
        self._z = np.asarray(z, dtype=np.float32)
        self.judged_at: list[int] = []
        self.frames_seen = 0

    def reset(self) -> None:
        self.frames_seen = 0

    def observe(self, frames: np.ndarray) -> None:
        self.frames_seen += len(frames)

    @property
    def z(self) -> np.ndarray:
        return self._z

    def uncertainty(self) -> float:
        return 0.0

    def judgement(self) -> WorldJudgement:
        self.judged_at.append(self.frames_seen)
        return WorldJudgement.from_latent(self._z)
