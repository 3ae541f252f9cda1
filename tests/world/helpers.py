"""Small builders for physics tests: worlds with hand-placed pucks."""

from __future__ import annotations

import numpy as np

from physlearn.world.setups import WorldSetup
from physlearn.world.simulator import BatchedWorlds
from physlearn.world.start_states import StartState

#: Four pucks parked far apart in the middle of the arena, at rest.
PARKED = np.array([[1.5, 1.2], [4.5, 1.2], [1.5, 2.8], [4.5, 2.8]])
NO_FORCES = WorldSetup((0.0,) * 6, "same")


def world(pos=PARKED, vel=None, setup: WorldSetup = NO_FORCES) -> BatchedWorlds:
    """A one-world simulator started from ``pos``/``vel`` (default: parked, at rest)."""
    pos = np.asarray(pos, dtype=float)
    vel = np.zeros_like(pos) if vel is None else np.asarray(vel, dtype=float)
    worlds = BatchedWorlds(1)
    worlds.reset_worlds([0], [setup], [StartState(pos, vel)])
    return worlds


def run_frames(worlds: BatchedWorlds, n: int, action: int = 0) -> np.ndarray:
    """Step ``n`` frames of one repeated action (a new action every 5 frames); returns (n, 22)."""
    frames = [worlds.step_frame(np.array([action]), k % 5 == 0)[0].copy() for k in range(n)]
    return np.array(frames)
