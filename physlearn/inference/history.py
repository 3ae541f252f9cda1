"""The frames of one world seen so far, and its windows (5 input frames, the next frame's pucks as target)."""

from __future__ import annotations

import numpy as np
import torch

from physlearn.data.windows import INPUT_FRAMES
from physlearn.models.relational import held_gate, surface_gate
from physlearn.observer.posterior import check_frames
from physlearn.world.constants import N_PUCKS
from physlearn.world.layout import PUCKS, held_so_far


class FrameHistory:
    """A growing (T, 22) float32 record; window t is frames t-5 .. t-1 with frame t's pucks as the target."""

    def __init__(self) -> None:
        self.frames = np.zeros((0, 0), dtype=np.float32)
        #: Per frame index: whether the window ending there is free motion (every puck free and unheld).
        self.free = np.zeros(0, dtype=bool)
        #: Per frame index and puck (T, 4): whether that puck touches nothing in the window ending there (held or
        #: not): ``untouched`` is this for every puck at once.
        self.puck_untouched = np.zeros((0, N_PUCKS), dtype=bool)
        #: Per frame (T, 4): the pucks held in it or before, which move with the held damping from then on.
        self.held_so_far = np.zeros((0, N_PUCKS), dtype=bool)

    @property
    def untouched(self) -> np.ndarray:
        """Per frame index: whether the window ending there touches nothing (no puck near a wall or a puck), held
        pucks or not: free motion for every puck that is not held."""
        return self.puck_untouched.all(axis=1)

    def __len__(self) -> int:
        return len(self.frames)

    def append(self, frames: np.ndarray) -> np.ndarray:
        """Add the next frames (n, 22); returns the targets (frame indices) of the windows they complete."""
        new = check_frames(frames).astype(np.float32)
        before = len(self.frames)
        self.frames = new if before == 0 else np.concatenate([self.frames, new])
        targets = np.arange(max(before, INPUT_FRAMES), len(self.frames))
        free = np.zeros(len(self.frames), dtype=bool)
        puck_untouched = np.zeros((len(self.frames), N_PUCKS), dtype=bool)
        free[: len(self.free)], puck_untouched[: len(self.puck_untouched)] = self.free, self.puck_untouched
        if len(targets):
            inputs = torch.from_numpy(self.windows(targets)[0])
            # contact_gate is 0 exactly where both of its parts are: the surface gate is computed once for all flags
            clear_pucks = surface_gate(inputs) == 0
            clear = clear_pucks.all(dim=1)
            puck_untouched[targets] = clear_pucks.numpy()
            free[targets] = (clear & (held_gate(inputs) == 0).all(dim=1)).numpy()
        self.free, self.puck_untouched = free, puck_untouched
        self.held_so_far = held_so_far(self.frames)
        return targets

    def windows(self, targets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Inputs (k, 5, 22) and targets (k, 16) of the windows ending at frames ``targets``."""
        targets = np.asarray(targets, dtype=np.int64)
        inputs = self.frames[targets[:, None] - INPUT_FRAMES + np.arange(INPUT_FRAMES)]
        return inputs, self.frames[targets][:, PUCKS]

    def damped(self, targets: np.ndarray) -> np.ndarray:
        """(k, 4) bool: the pucks that move with the held damping in the steps to frames ``targets`` (those held at
        or before the window's last input frame)."""
        return self.held_so_far[np.asarray(targets, dtype=np.int64) - 1]

    def recent_targets(self, frames: int, free_only: bool = False) -> np.ndarray:
        """The targets of the windows within the last ``frames`` frames (0: all); ``free_only``: of those in free
        motion only (:func:`physlearn.models.relational.contact_gate` 0 for every puck)."""
        first = INPUT_FRAMES if not frames else max(INPUT_FRAMES, len(self.frames) - frames)
        targets = np.arange(first, len(self.frames))
        return targets[self.free[targets]] if free_only else targets
