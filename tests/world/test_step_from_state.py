"""The public step-from-state calls (physics_step, drag_held_pucks) are the step the world takes itself."""

from __future__ import annotations

import numpy as np

from physlearn.world.constants import FRAMES_PER_ACTION, PUCK_RADIUS
from physlearn.world.layout import CURSOR, HELD, POS, puck_view
from physlearn.world.setups import random_setup
from physlearn.world.simulator import NOTHING_HELD, BatchedWorlds
from physlearn.world.start_states import sample_starts

from .helpers import PARKED, world


def _twins(n_worlds: int, seed: int) -> tuple[BatchedWorlds, BatchedWorlds]:
    rng = np.random.default_rng(seed)
    setups = [random_setup(rng) for _ in range(n_worlds)]
    starts = sample_starts(rng, n_worlds)
    twins = BatchedWorlds(n_worlds), BatchedWorlds(n_worlds)
    for worlds in twins:
        worlds.reset_worlds(np.arange(n_worlds), setups, starts)
    return twins


def test_driving_from_recorded_frames_gives_the_worlds_own_frames_bit_for_bit():
    """A twin driven as the oracle and the observer drive a world (physics_step, the recorded cursor and held
    puck, drag_held_pucks) records the frames the world itself records with actions, grabs and contacts."""
    n_worlds, n_frames = 16, 600
    acting, following = _twins(n_worlds, seed=11)
    actions = np.random.default_rng(12).integers(0, 6, size=(n_frames // FRAMES_PER_ACTION, n_worlds))
    held_frames = 0
    closest = np.inf
    for f in range(n_frames):
        recorded = acting.step_frame(actions[f // FRAMES_PER_ACTION], f % FRAMES_PER_ACTION == 0).copy()
        following.physics_step()
        np.testing.assert_array_equal(puck_view(following.frame()), puck_view(recorded))
        following.cursor_pos[:] = recorded[:, CURSOR]
        following.held[:] = np.where(recorded[:, HELD].any(axis=1), recorded[:, HELD].argmax(axis=1), NOTHING_HELD)
        following.drag_held_pucks()
        np.testing.assert_array_equal(following.vel, acting.vel)
        np.testing.assert_array_equal(following.spin, acting.spin)
        held_frames += int((acting.held != NOTHING_HELD).sum())
        pos = puck_view(recorded)[..., POS]
        gaps = np.linalg.norm(pos[:, :, None] - pos[:, None, :], axis=-1) + np.eye(4) * 1e9
        closest = min(closest, gaps.min())
    assert held_frames > 100, "the play holds pucks, so the drag is exercised"
    assert closest < 2 * PUCK_RADIUS + 0.01, "pucks touch, so the contact solve is exercised"


def test_a_step_without_the_pair_contact_solve_is_the_same_step_in_free_flight():
    vel = np.array([[1.0, 0.5], [-0.5, 1.0], [0.3, -0.7], [-1.0, -0.2]])
    solved, free = world(PARKED, vel), world(PARKED, vel)
    for _ in range(50):
        solved.physics_step()
        free.physics_step(contact_solve=False)
    np.testing.assert_array_equal(free.pos, solved.pos)
    np.testing.assert_array_equal(free.vel, solved.vel)
    assert np.abs(free.pos - PARKED).max() > 0.5, "the pucks moved"
