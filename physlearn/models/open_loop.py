"""Open-loop rollouts of a one-step predictor, and their position error: shared by Table 6.1's rollout table
(:mod:`physlearn.evaluation.predictor_table`) and the active-learning curve's rollout measure
(:mod:`physlearn.training.world_measures`).

From a window of 5 true frames, predict the next frame's pucks, append it (the cursor and held columns taken from
the data, since the cursor is an input the predictor does not model), predict again, and so on. The error after h
frames is the distance between predicted and true puck centres, averaged over pucks and rollouts, in metres.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import torch

from physlearn.data.windows import INPUT_FRAMES
from physlearn.world.layout import POS, PUCKS, puck_view

#: A one-step predictor: inputs (B, 5, 22) -> the next frame's pucks (B, 16).
StepFn = Callable[[torch.Tensor], torch.Tensor]


def rollout_starts(
    n_trials: int, trial_frames: int, starts: int, horizon: int, seed: int
) -> tuple[np.ndarray, np.ndarray]:
    """``starts`` random (trial, first frame) pairs with room for a ``horizon``-frame rollout."""
    if trial_frames < INPUT_FRAMES + horizon:
        raise ValueError(f"trials of {trial_frames} frames are too short for {horizon}-frame rollouts")
    rng = np.random.default_rng(seed)
    trial = rng.integers(0, n_trials, size=starts)
    start = rng.integers(0, trial_frames - INPUT_FRAMES - horizon + 1, size=starts)
    return trial, start


def rollout_windows(frames: np.ndarray, trial: np.ndarray, start: np.ndarray, horizon: int) -> np.ndarray:
    """The true frames (S, 5 + horizon, 22) of each rollout."""
    return frames[trial[:, None], start[:, None] + np.arange(INPUT_FRAMES + horizon)]


@torch.no_grad()
def open_loop(step: StepFn, window: np.ndarray, horizon: int) -> torch.Tensor:
    """The predicted puck states (S, horizon, 4, 4) of an open-loop rollout of ``step`` over true ``window``s."""
    seq = torch.from_numpy(np.array(window, dtype=np.float32))  # a copy: the rollout writes into it
    for h in range(horizon):
        seq[:, INPUT_FRAMES + h, PUCKS] = step(seq[:, h : h + INPUT_FRAMES]).to(seq.dtype)
    return puck_view(seq[:, INPUT_FRAMES : INPUT_FRAMES + horizon])


def start_position_errors(predicted: torch.Tensor, window: np.ndarray, horizons: Sequence[int]) -> np.ndarray:
    """Per rollout start (S, len(horizons)): its mean puck-centre distance (m) from the truth after each horizon."""
    truth = torch.from_numpy(np.ascontiguousarray(puck_view(window[:, INPUT_FRAMES:]), dtype=np.float32))
    dist = torch.linalg.norm(predicted[..., POS].float() - truth[:, : predicted.shape[1], :, POS], dim=-1)
    return dist.mean(dim=2)[:, [h - 1 for h in horizons]].numpy()


def position_errors(predicted: torch.Tensor, window: np.ndarray, horizons: Sequence[int]) -> dict[int, float]:
    """Mean puck-centre distance (m) after each horizon between ``predicted`` (S, H, 4, 4) and the true window."""
    per_horizon = start_position_errors(predicted, window, horizons).mean(axis=0)
    return {h: float(e) for h, e in zip(horizons, per_horizon, strict=True)}
