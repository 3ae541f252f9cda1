"""A new world's held-out test set for active learning, and the free-flight windows in it."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from physlearn.data.generate import DataConfig, generate
from physlearn.data.shards import MANIFEST, load_trials
from physlearn.data.windows import WindowedSamples
from physlearn.training.world_measures import velocity_jumps
from physlearn.world.constants import CENTRE_X_MAX, CENTRE_X_MIN, CENTRE_Y_MAX, CENTRE_Y_MIN, N_PUCKS, PUCK_RADIUS
from physlearn.world.layout import HELD, POS, PUCK_FIELDS, puck_view

#: Offset of the test set's random seed from the run's, so test trials are never trials played.
TEST_SEED_OFFSET = 7919
#: A window is free flight when every puck stays this far beyond touching another puck or a wall.
FREE_FLIGHT_MARGIN = 0.05
#: ... and no puck's velocity jumps (:data:`~physlearn.training.world_measures.VELOCITY_JUMP`, 0.5 m/s) between two
#: frames: pucks move up to 0.17 m per frame, so the margin alone misses bounces inside a frame (issue 9 measured 22
#: of 1,158 "free-flight" windows of one world with such a jump, carrying 73% of the free-flight loss).


def world_test_set(
    setup: list, trials: int, samples: int, seed: int, directory: Path
) -> tuple[WindowedSamples, np.ndarray, np.ndarray]:
    """The world's held-out test set (generated once into ``directory``): its windows, a fixed random
    sample of ``samples`` of them, and the sample's *free-flight* subset (see :func:`free_flight`)."""
    if not (directory / MANIFEST).exists():
        data = DataConfig(
            name="world_test",
            trials=trials,
            interactive_fraction=0.5,
            no_force_fraction=0.0,
            setup=list(setup),
            seed=seed + TEST_SEED_OFFSET,
            trials_per_shard=trials,
            workers=0,
        )
        generate(data, directory, progress=False)
    windows = WindowedSamples(load_trials(directory).frames)
    rng = np.random.default_rng(np.random.SeedSequence([seed, 17]))
    index = np.sort(rng.choice(len(windows), size=min(samples, len(windows)), replace=False))
    inputs, targets = windows.batch(index)
    return windows, index, index[free_flight(inputs, targets)]


def free_flight(inputs: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """Which windows (B,) have no contact, no held puck and no velocity jump in their 5 input frames and target.

    There a puck's velocity changes only by damping and the world's hidden pair forces. Over one frame those change
    the loss by about 4e-5, so this loss measures kinematics more than forces (the rollout errors of
    :mod:`physlearn.training.world_measures` are where forces add up); it is kept because on all windows the loss is
    dominated by collisions.
    """
    pos = np.concatenate(
        [puck_view(inputs)[..., POS], targets.reshape(len(targets), 1, N_PUCKS, len(PUCK_FIELDS))[..., POS]], axis=1
    )
    low = np.array([CENTRE_X_MIN, CENTRE_Y_MIN]) + FREE_FLIGHT_MARGIN
    high = np.array([CENTRE_X_MAX, CENTRE_Y_MAX]) - FREE_FLIGHT_MARGIN
    clear_of_walls = ((pos >= low) & (pos <= high)).all(axis=(1, 2, 3))
    i, j = np.triu_indices(pos.shape[2], 1)
    gaps = np.linalg.norm(pos[:, :, i] - pos[:, :, j], axis=-1)
    clear_of_pucks = (gaps > 2 * PUCK_RADIUS + FREE_FLIGHT_MARGIN).all(axis=(1, 2))
    nothing_held = ~inputs[..., HELD].any(axis=(1, 2))
    return clear_of_walls & clear_of_pucks & nothing_held & ~velocity_jumps(inputs, targets)
