"""A world in a batch gives exactly the frames it gives alone, and resets forget the past."""

from __future__ import annotations

import numpy as np
import pytest
from _contact_windows import SETUP, contact_windows

from physlearn.world.setups import WorldSetup, random_setup
from physlearn.world.simulator import BatchedWorlds
from physlearn.world.start_states import sample_starts


def _run(worlds: BatchedWorlds, actions: np.ndarray) -> np.ndarray:
    frames = [worlds.run_opening()] + [worlds.step_action(a) for a in actions]
    return np.concatenate(frames, axis=1)


def test_world_in_batch_of_64_equals_world_alone():
    rng = np.random.default_rng(7)
    n_worlds, n_actions = 64, 200
    setups = [random_setup(rng) for _ in range(n_worlds)]
    starts = sample_starts(rng, n_worlds)
    actions = rng.integers(0, 6, size=(n_actions, n_worlds))
    batch = BatchedWorlds(n_worlds)
    batch.reset_worlds(np.arange(n_worlds), setups, starts)
    batched = _run(batch, actions)
    for m in rng.choice(n_worlds, size=8, replace=False):
        alone = BatchedWorlds(1)
        alone.reset_worlds([0], [setups[m]], [starts[m]])
        np.testing.assert_array_equal(_run(alone, actions[:, m : m + 1])[0], batched[m])


def test_reset_forgets_the_previous_episode():
    rng = np.random.default_rng(3)
    setups = [random_setup(rng) for _ in range(16)]
    starts = sample_starts(rng, 16)
    fresh = BatchedWorlds(16)
    fresh.reset_worlds(np.arange(16), setups, starts)
    expected = _run(fresh, np.zeros((3, 16), dtype=int))
    used = BatchedWorlds(16)
    used.reset_worlds(np.arange(16), [random_setup(rng) for _ in range(16)], sample_starts(rng, 16))
    _run(used, rng.integers(0, 6, size=(50, 16)))  # pucks collide, get held, overlap...
    used.reset_worlds(np.arange(16), setups, starts)
    np.testing.assert_array_equal(_run(used, np.zeros((3, 16), dtype=int)), expected)


def test_pucks_stay_in_the_free_interior_over_long_random_play():
    rng = np.random.default_rng(11)
    worlds = BatchedWorlds(32)
    worlds.reset_worlds(np.arange(32), [random_setup(rng) for _ in range(32)], sample_starts(rng, 32))
    frames = _run(worlds, rng.integers(0, 6, size=(360, 32)))
    from physlearn.world.constants import CENTRE_X_MAX, CENTRE_X_MIN, CENTRE_Y_MAX, CENTRE_Y_MIN, LINEAR_SLOP
    from physlearn.world.layout import POS, puck_view

    pos = puck_view(frames)[..., POS]
    # Box2D stops an impact at the face to within its root finder's tolerance, and a puck already in the walls'
    # skin that another pushes may come up to a linear slop closer (b2TimeOfImpact's target) before the wall's
    # position correction pushes it back.
    margin = LINEAR_SLOP
    assert pos[..., 0].min() >= CENTRE_X_MIN - margin and pos[..., 0].max() <= CENTRE_X_MAX + margin
    assert pos[..., 1].min() >= CENTRE_Y_MIN - margin and pos[..., 1].max() <= CENTRE_Y_MAX + margin
    assert np.isfinite(frames).all()


def test_batch_size_is_bounded():
    with pytest.raises(ValueError):
        BatchedWorlds(0)


def test_forget_contacts_makes_a_used_space_step_like_a_fresh_one():
    """Pucks pressed together leave cached contact impulses and overlap corrections; after forget_contacts the next
    step from other pressed-together pucks is bit for bit a fresh simulator's (and without it, it is not)."""
    setups = [WorldSetup.parse(SETUP)] * 8
    starts = sample_starts(np.random.default_rng(0), 8)
    mine, before = contact_windows(8, seed=1, frames=1)[:, 0], contact_windows(8, seed=2, frames=1)[:, 0]
    fresh = BatchedWorlds(8)
    fresh.reset_worlds(np.arange(8), setups, starts)
    expected = fresh.next_from_frames(mine)
    used = BatchedWorlds(8)
    used.reset_worlds(np.arange(8), setups, starts)
    used.next_from_frames(before)
    assert np.any(used.next_from_frames(mine) != expected)
    used.next_from_frames(before)
    used.forget_contacts()
    np.testing.assert_array_equal(used.next_from_frames(mine), expected)
