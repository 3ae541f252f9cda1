"""The agent's extrinsic rewards for one action (docs/agent.md), over many worlds at once.

* **catch**: +5 on the action that grabs a puck;
* **approach**, while nothing is held: ``clip(max((x0-xt)/x0, 0) + max((y0-yt)/y0, 0), 0, 2)``
  with ``x0, y0`` the per-axis distances from the cursor to the puck nearest it when the
  action starts and ``xt, yt`` to the same puck when it ends (an axis already at 0 scores 1).
"""

from __future__ import annotations

import numpy as np

from physlearn.world.layout import CURSOR, HELD, POS, puck_view

CATCH_REWARD = 5.0
MAX_APPROACH_REWARD = 2.0


def is_holding(frames: np.ndarray) -> np.ndarray:
    """Whether a puck is held in each frame (...,)."""
    return frames[..., HELD].any(axis=-1)


def approach_reward(start_frame: np.ndarray, end_frame: np.ndarray) -> np.ndarray:
    """Approach reward (M,) from the frames (M, 22) before and after an action; 0 while holding."""
    cursor0 = start_frame[:, CURSOR]
    pucks0 = puck_view(start_frame)[..., POS]
    nearest = np.linalg.norm(pucks0 - cursor0[:, None, :], axis=-1).argmin(axis=-1)
    rows = np.arange(len(start_frame))
    gap0 = np.abs(pucks0[rows, nearest] - cursor0)
    gap_t = np.abs(puck_view(end_frame)[rows, nearest][..., POS] - end_frame[:, CURSOR])
    with np.errstate(divide="ignore", invalid="ignore"):
        progress = np.where(gap0 > 0, np.maximum((gap0 - gap_t) / gap0, 0.0), 1.0)
    reward = np.clip(progress.sum(axis=-1), 0.0, MAX_APPROACH_REWARD)
    return np.where(is_holding(start_frame), 0.0, reward)


def catch_happened(start_frame: np.ndarray, end_frame: np.ndarray) -> np.ndarray:
    """Whether each world (M,) went from holding nothing to holding a puck during the action."""
    return ~is_holding(start_frame) & is_holding(end_frame)


def extrinsic_reward(start_frame: np.ndarray, end_frame: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(reward, caught) per world: catch on the grabbing action, else approach while nothing is held."""
    caught = catch_happened(start_frame, end_frame)
    reward = np.where(caught, CATCH_REWARD, approach_reward(start_frame, end_frame))
    return reward, caught
