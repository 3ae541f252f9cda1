"""Baselines for the world predictor (dissertation section 6.2, plus one with the world's damping).

Each maps inputs (B, 5, 22) to a prediction (B, 16) of the next frame's puck values, except
*random*, which needs the other trials: it predicts the frame at the same time step of a randomly
chosen *other* trial of the same set.
"""

from __future__ import annotations

import numpy as np
import torch

from physlearn.world.constants import DT, FREE_DAMPING
from physlearn.world.layout import POS, PUCKS, VEL, puck_view

BASELINES = ("random", "infinite_inertia", "constant_velocity")


def infinite_inertia(inputs: torch.Tensor) -> torch.Tensor:
    """The last input frame's pucks, unchanged."""
    return inputs[:, -1, PUCKS]


def constant_velocity_step(pucks: torch.Tensor) -> torch.Tensor:
    """One free frame of (..., 4, 4) puck states in Box2D's order: damp, then move.

    ``v *= 1 - dt * 0.05`` then ``x += dt * v``: no forces, no contacts, no walls.
    """
    out = pucks.clone()
    out[..., VEL] = pucks[..., VEL] * (1.0 - DT * FREE_DAMPING)
    out[..., POS] = pucks[..., POS] + DT * out[..., VEL]
    return out


def constant_velocity(inputs: torch.Tensor) -> torch.Tensor:
    """The last input frame's pucks moved one frame at their velocity, with free damping."""
    last = inputs[:, -1]
    return constant_velocity_step(puck_view(last)).reshape(len(last), -1)


def other_trials(trial: np.ndarray, n_trials: int, rng: np.random.Generator) -> np.ndarray:
    """For each trial id, a uniformly random different trial id (the same one if there is only one)."""
    if n_trials < 2:
        return np.asarray(trial).copy()
    return (np.asarray(trial) + rng.integers(1, n_trials, size=len(trial))) % n_trials


def random_frames(frames: np.ndarray, trial: np.ndarray, time: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Random baseline: pucks (B, 16) of the frame at ``time`` in a random other trial."""
    return frames[other_trials(trial, frames.shape[0], rng), time][:, PUCKS]
