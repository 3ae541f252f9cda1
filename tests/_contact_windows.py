"""Windows whose last input frame has pucks 1 and 2 pressed together: each one leaves contact history.

For the history tests (tests/evaluation/test_oracle.py, tests/training/test_world_measures.py,
tests/world/test_batching.py): a slot that simulated one of these windows has cached contact impulses for that pair,
which the next window in the slot, also a contact of that pair, would warm-start from if the oracle did not clear
them.
"""

from __future__ import annotations

import numpy as np

from physlearn.data.shards import TrialSet
from physlearn.data.windows import INPUT_FRAMES
from physlearn.world.constants import PUCK_RADIUS
from physlearn.world.layout import FRAME_SIZE, POS, VEL, puck_view

#: A world with pair forces and a heavy puck, so the setup matters to every step.
SETUP = [0, 3, 0, 3, -3, 0, "B"]


def contact_windows(n: int, seed: int, frames: int = INPUT_FRAMES + 1) -> np.ndarray:
    """``n`` windows (n, frames, 22), every frame the same: pucks 1 and 2 overlapping by up to 4 cm and approaching
    each other at up to 2 m/s, pucks 3 and 4 apart, in random places; the cursor in the middle, nothing held."""
    rng = np.random.default_rng(seed)
    state = np.zeros((n, FRAME_SIZE))
    state[:, :2] = [3.0, 2.0]
    pucks = puck_view(state)
    centre = rng.uniform([1.5, 1.0], [2.5, 3.0], size=(n, 2))
    angle = rng.uniform(0, 2 * np.pi, n)
    normal = np.stack([np.cos(angle), np.sin(angle)], axis=1)
    pucks[:, 0, POS] = centre
    pucks[:, 1, POS] = centre + normal * (2 * PUCK_RADIUS - rng.uniform(0.0, 0.04, (n, 1)))
    pucks[:, 0, VEL] = normal * rng.uniform(0.1, 1.0, (n, 1)) + rng.normal(0, 0.3, (n, 2))
    pucks[:, 1, VEL] = -normal * rng.uniform(0.1, 1.0, (n, 1)) + rng.normal(0, 0.3, (n, 2))
    pucks[:, 2, POS] = rng.uniform([3.8, 0.8], [5.2, 1.6], size=(n, 2))
    pucks[:, 3, POS] = rng.uniform([3.8, 2.4], [5.2, 3.2], size=(n, 2))
    pucks[:, 2:, VEL] = rng.normal(0, 0.3, (n, 2, 2))
    return np.repeat(state[:, None], frames, axis=1)


def contact_trials(n: int, seed: int, frames: int) -> TrialSet:
    """A trial set of :func:`contact_windows`, one per trial, every trial in the world :data:`SETUP`."""
    windows = contact_windows(n, seed, frames).astype(np.float32)
    manifest = {"setups": [SETUP] * n}
    return TrialSet(windows, np.zeros(n, bool), np.ones(n, bool), manifest, None)
