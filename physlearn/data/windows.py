"""Windowed samples (5 input frames, the next frame's pucks as target) without copying frames.

A sample is named by one integer ``i``: trial ``i // W`` and first input frame ``i % W``, with
``W = T - 5`` windows per trial of ``T`` frames. Nothing but the trial tensor (N, T, 22) is kept;
a batch is built at batch time by one fancy index, ``frames[trial[:, None], start[:, None] + 0..5]``.
1000 trials of 1800 frames hold 158 MB as float32; the five-fold copy would be 790 MB more.
"""

from __future__ import annotations

import numpy as np

from physlearn.world.layout import PUCKS, puck_view

INPUT_FRAMES = 5
_OFFSETS = np.arange(INPUT_FRAMES + 1)


class WindowedSamples:
    """All windows of a trial tensor ``frames`` (N, T, 22), addressed by a flat sample index."""

    def __init__(self, frames: np.ndarray):
        if frames.ndim != 3 or frames.shape[1] <= INPUT_FRAMES:
            raise ValueError(f"frames must be (trials, frames > {INPUT_FRAMES}, 22), got {frames.shape}")
        self.frames = frames
        self.windows_per_trial = frames.shape[1] - INPUT_FRAMES

    def __len__(self) -> int:
        return self.frames.shape[0] * self.windows_per_trial

    def locate(self, index: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(trial, first input frame) of each flat sample index."""
        index = np.asarray(index)
        return index // self.windows_per_trial, index % self.windows_per_trial

    def batch(self, index: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Inputs (B, 5, 22) and targets (B, 16) of the samples ``index``."""
        trial, start = self.locate(index)
        window = self.frames[trial[:, None], start[:, None] + _OFFSETS]
        return window[:, :INPUT_FRAMES], window[:, INPUT_FRAMES, PUCKS]

    def epoch_order(self, rng: np.random.Generator, samples: int = 0) -> np.ndarray:
        """A random order of all samples, or of ``samples`` of them drawn without replacement."""
        n = len(self)
        if samples and samples < n:
            return rng.choice(n, size=samples, replace=False)
        return rng.permutation(n)


def element_stds(frames: np.ndarray) -> np.ndarray:
    """Per-element std of x, y, vx, vy over all frames, averaged over the 4 pucks: (4,)."""
    pucks = puck_view(frames.reshape(-1, frames.shape[-1])).astype(np.float64)
    return pucks.std(axis=0).mean(axis=0)


def loss_weights(frames: np.ndarray) -> np.ndarray:
    """The weighted loss's weights (docs/predictor.md; dissertation Table 3.1): element stds over their sum."""
    stds = element_stds(frames)
    return stds / stds.sum()
