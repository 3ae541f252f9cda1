"""The physics against closed forms and the reference simulator's rules (docs/world.md)."""

from __future__ import annotations

import numpy as np
import pytest

from physlearn.world.constants import (
    CENTRE_X_MAX,
    CENTRE_X_MIN,
    CENTRE_Y_MIN,
    DT,
    FREE_DAMPING,
    POLYGON_SKIN,
    PUCK_AREA,
    PUCK_RADIUS,
    PUCK_WALL_RESTITUTION,
)
from physlearn.world.layout import POS, VEL, puck_view
from physlearn.world.setups import WorldSetup
from physlearn.world.walls import CONTACT_ARM, rolling_spin

from .helpers import PARKED, run_frames, world


def test_free_flight_matches_damped_closed_form():
    vel = np.zeros((4, 2))
    vel[0] = (0.6, 0.3)  # slow enough to stay clear of walls and pucks for 60 frames
    frames = run_frames(world(vel=vel), 60)
    decay = 1.0 - DT * FREE_DAMPING
    n = np.arange(1, 61)
    expected_v = np.outer(decay**n, vel[0])
    expected_x = PARKED[0] + DT * np.outer(np.cumsum(decay**n), vel[0])
    puck0 = puck_view(frames)[:, 0]
    np.testing.assert_allclose(puck0[:, VEL], expected_v, rtol=0, atol=1e-12)
    np.testing.assert_allclose(puck0[:, POS], expected_x, rtol=0, atol=1e-12)
    # The other pucks never move.
    np.testing.assert_array_equal(puck_view(frames)[:, 1:, POS], np.broadcast_to(PARKED[1:], (60, 3, 2)))


@pytest.mark.parametrize("strength", [3.0, -3.0])
@pytest.mark.parametrize("heavy", ["same", "B"])
def test_pair_force_law(strength, heavy):
    """One step of a single A-B pair: dv_A = dt G M_B / r^2 towards B (positive attracts)."""
    setup = WorldSetup((strength, 0, 0, 0, 0, 0), heavy)
    pos = np.array([[2.0, 2.0], [3.0, 2.0], [1.0, 1.0], [5.0, 3.0]])
    frame = run_frames(world(pos=pos, setup=setup), 1)[0]
    masses = setup.body_masses
    r = 1.0
    decay = 1.0 - DT * FREE_DAMPING
    expected_a = DT * strength * masses[1] / r**2 * decay  # along +x, towards B
    expected_b = -DT * strength * masses[0] / r**2 * decay
    pucks = puck_view(frame)
    assert pucks[0, 2] == pytest.approx(expected_a, rel=1e-12)
    assert pucks[1, 2] == pytest.approx(expected_b, rel=1e-12)
    assert pucks[0, 3] == pucks[1, 3] == 0.0
    # Momentum of the pair is conserved by the force (body masses, nominal mass as density).
    assert masses[0] * pucks[0, 2] + masses[1] * pucks[1, 2] == pytest.approx(0.0, abs=1e-12)
    assert masses[0] == pytest.approx((2.0 if heavy == "A" else 1.0) * PUCK_AREA)


def test_fast_wall_hit_bounces_at_impact_without_penetrating():
    pos = PARKED.copy()
    pos[0] = (0.6, 1.2)
    vel = np.zeros((4, 2))
    vel[0] = (-6.0, 0.0)
    frames = run_frames(world(pos=pos, vel=vel), 12)
    x = puck_view(frames)[:, 0, 0]
    vx = puck_view(frames)[:, 0, 2]
    assert x.min() >= CENTRE_X_MIN - 1e-12  # never inside the wall
    bounce = int(np.argmax(vx > 0))
    assert bounce > 0
    # Restitution 0.98 (times one step's damping) on the normal component.
    assert vx[bounce] / -vx[bounce - 1] == pytest.approx(PUCK_WALL_RESTITUTION * (1 - DT * FREE_DAMPING), rel=1e-9)
    # It travelled the rest of the step with the new velocity, from the face it touched.
    before = x[bounce - 1]
    speed_in, speed_out = -vx[bounce - 1] * (1 - DT * FREE_DAMPING), vx[bounce]
    fraction_before_impact = (before - CENTRE_X_MIN) / (speed_in * DT)
    assert x[bounce] == pytest.approx(CENTRE_X_MIN + (1 - fraction_before_impact) * speed_out * DT, abs=1e-12)


def test_slow_wall_approach_is_inelastic():
    pos = PARKED.copy()
    pos[1] = (CENTRE_X_MAX - 0.02, 1.2)
    vel = np.zeros((4, 2))
    vel[1] = (0.8, 0.0)  # below Box2D's 1 m/s restitution threshold
    frames = run_frames(world(pos=pos, vel=vel), 10)
    puck = puck_view(frames)[:, 1]
    # Box2D stops it as soon as it is within the wall's skin, short of the face, and it stays.
    assert puck[:, 0].max() <= CENTRE_X_MAX
    assert CENTRE_X_MAX - puck[-1, 0] < POLYGON_SKIN
    assert (puck[-3:, 2] == 0.0).all()


def test_wall_friction_trades_tangential_speed_for_spin():
    pos = PARKED.copy()
    pos[0] = (2.0, CENTRE_Y_MIN + 0.05)
    vel = np.zeros((4, 2))
    vel[0] = (3.0, -4.0)
    worlds = world(pos=pos, vel=vel)
    frame = run_frames(worlds, 1)[0]  # it hits the bottom wall within the first step
    assert puck_view(frame)[0, 3] > 0
    vx_before, vx_after = 3.0, puck_view(frame)[0, 2]
    # Sticking friction with the contact arm: the rim's slip is removed, tangent mass m/(1 + 2 (a/R)^2).
    keep = 1 - 1 / (1 + 2 * (CONTACT_ARM / PUCK_RADIUS) ** 2)
    assert vx_after == pytest.approx(vx_before * (1 - DT * FREE_DAMPING) * keep, rel=1e-9)
    assert worlds.spin[0, 0] != 0.0
    # The friction stuck, so the puck leaves the bottom face (axis 1, inward normal +1) rolling along it.
    assert worlds.spin[0, 0] == pytest.approx(rolling_spin(vx_after, 1, 1.0), rel=1e-9)
    assert rolling_spin(vx_after, 1, -1.0) == -rolling_spin(vx_after, 1, 1.0)


def test_head_on_collision_exchanges_velocities_and_keeps_momentum():
    pos = np.array([[2.0, 2.0], [3.0, 2.0], [1.0, 1.0], [5.0, 3.0]])
    vel = np.zeros((4, 2))
    vel[0] = (4.0, 0.0)
    frames = run_frames(world(pos=pos, vel=vel), 20)
    pucks = puck_view(frames)
    gap = pucks[:, 1, 0] - pucks[:, 0, 0]
    assert gap.min() > 2 * PUCK_RADIUS - 0.1  # discrete contacts overlap a little, then separate
    final_a, final_b = pucks[-1, 0, 2], pucks[-1, 1, 2]
    assert final_b > 3.5 and abs(final_a) < 0.2  # equal masses swap their speeds (e = 0.98)
    momentum_before = 4.0 * (1 - DT * FREE_DAMPING) ** 20
    assert final_a + final_b == pytest.approx(momentum_before, rel=1e-6)


def test_slow_puck_contact_does_not_bounce():
    pos = np.array([[2.0, 2.0], [2.52, 2.0], [1.0, 1.0], [5.0, 3.0]])
    vel = np.zeros((4, 2))
    vel[0] = (0.5, 0.0)
    pucks = puck_view(run_frames(world(pos=pos, vel=vel), 30))
    # Inelastic: after contact both move together at about half the speed, neither backwards.
    assert pucks[-1, 0, 2] >= -1e-9
    assert pucks[-1, 0, 2] == pytest.approx(pucks[-1, 1, 2], abs=0.02)
