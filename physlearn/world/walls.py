"""Puck-wall contacts, resolved as the reference Box2D simulator resolves them, over all worlds at once.

Box2D treats the walls in two ways, and both are reproduced here:

* **Discrete contact.** A polygon carries a skin of ``POLYGON_SKIN``; a puck whose centre is
  within ``PUCK_RADIUS + POLYGON_SKIN`` of a wall face at the start of a step is in contact, and
  the velocity solver removes its approach (restitution above the velocity threshold, friction
  against spin) before it moves.
* **Time of impact.** A puck that would cross a face during the step stops where it touches
  (centre ``PUCK_RADIUS`` from the face), bounces there, and travels the rest of the step with its
  new velocity, so it never penetrates.

The kernels are compiled with numba: a frame touches only a few pucks near the walls, and a
loop over pucks does that in microseconds, where array expressions pay numpy's call overhead many
times over. Each puck is treated on its own, so a world's result never depends on its batch.
Arrays are ``pos``/``vel`` (N, 2) and ``spin`` (N,) over all pucks of all worlds; axis 0 holds the
x walls (left/right), axis 1 the y walls (bottom/top).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from physlearn.world.constants import (
    CENTRE_X_MAX,
    CENTRE_X_MIN,
    CENTRE_Y_MAX,
    CENTRE_Y_MIN,
    DT,
    POLYGON_SKIN,
    PUCK_RADIUS,
    PUCK_WALL_FRICTION,
    PUCK_WALL_RESTITUTION,
    RESTITUTION_VELOCITY_THRESHOLD,
)

_CENTRE_LOW = np.array([CENTRE_X_MIN, CENTRE_Y_MIN])
_CENTRE_HIGH = np.array([CENTRE_X_MAX, CENTRE_Y_MAX])
#: Sign of (omega x r) along the tangent for each axis's contact, r = -normal * arm.
_SPIN_SIGN = np.array([-1.0, 1.0])
#: Distance from a puck's centre to its wall contact point. Box2D puts the contact point
#: between the circle's surface and the polygon's skin, a little inside the rim. The value is
#: fitted to the reference trajectories: a puck's first bounce keeps 0.6615 of its tangential
#: velocity (sticking friction with this arm), where a contact at the rim would keep 0.6661.
CONTACT_ARM = 0.2474
#: Moment of inertia of a solid disc per unit mass.
_INERTIA_PER_MASS = PUCK_RADIUS**2 / 2
#: Tangential effective mass per unit mass at the contact point: 1 / (1 + arm^2 m / I).
_TANGENT_MASS_FRACTION = 1.0 / (1.0 + CONTACT_ARM**2 / _INERTIA_PER_MASS)
#: Most bounces one puck can make within one step (a corner takes two).
MAX_IMPACTS = 3


def rolling_spin(tangent_velocity: np.ndarray, axis: int, normal: float) -> np.ndarray:
    """The spin at which a puck touching a wall rolls along it without slipping (its contact point at rest).

    ``axis`` is the wall's normal axis (0: a side wall, 1: the floor or ceiling) and ``normal`` the face's inward
    normal along it (+1 for the low face, -1 for the high one); ``tangent_velocity`` is the velocity along the face.
    It is the spin that makes :func:`_bounce`'s slip zero, and where a sticking bounce leaves the spin.
    """
    return -tangent_velocity / (_SPIN_SIGN[axis] * normal * CONTACT_ARM)


@njit(cache=True)
def _bounce(vel, spin, k, axis, normal):
    """One wall contact impulse on puck ``k`` along ``axis`` (normal +1 or -1), if it approaches.

    Normal: the approach speed is reversed times restitution, or stopped when slower than the
    threshold. Tangent: friction drives the contact point's slip towards zero, bounded by mu
    times the normal impulse; it changes both the tangential velocity and the spin. Impulses are
    per unit mass, so masses cancel.
    """
    normal_speed = vel[k, axis] * normal
    if normal_speed >= 0.0:
        return
    new_normal_speed = -PUCK_WALL_RESTITUTION * normal_speed if -normal_speed > RESTITUTION_VELOCITY_THRESHOLD else 0.0
    normal_impulse = new_normal_speed - normal_speed
    tangent = 1 - axis
    slip = vel[k, tangent] + _SPIN_SIGN[axis] * spin[k] * normal * CONTACT_ARM
    limit = PUCK_WALL_FRICTION * normal_impulse
    tangent_impulse = min(max(-slip * _TANGENT_MASS_FRACTION, -limit), limit)
    vel[k, axis] += normal_impulse * normal
    vel[k, tangent] += tangent_impulse
    spin[k] += _SPIN_SIGN[axis] * normal * tangent_impulse * (CONTACT_ARM / _INERTIA_PER_MASS)


@njit(cache=True)
def _discrete(pos, vel, spin):
    for k in range(pos.shape[0]):
        for axis in range(2):
            if pos[k, axis] < _CENTRE_LOW[axis] + POLYGON_SKIN:
                _bounce(vel, spin, k, axis, 1.0)
            elif pos[k, axis] > _CENTRE_HIGH[axis] - POLYGON_SKIN:
                _bounce(vel, spin, k, axis, -1.0)


@njit(cache=True)
def _advance(start, vel, spin, end):
    for k in range(start.shape[0]):
        x = min(max(start[k, 0], _CENTRE_LOW[0]), _CENTRE_HIGH[0])
        y = min(max(start[k, 1], _CENTRE_LOW[1]), _CENTRE_HIGH[1])
        remaining = 1.0
        for _ in range(MAX_IMPACTS):
            p = (x, y)
            first, first_axis, face = 2.0, -1, 0.0
            for axis in range(2):
                travel = vel[k, axis] * DT * remaining
                target = p[axis] + travel
                if target < _CENTRE_LOW[axis]:
                    fraction, limit = (_CENTRE_LOW[axis] - p[axis]) / travel, _CENTRE_LOW[axis]
                elif target > _CENTRE_HIGH[axis]:
                    fraction, limit = (_CENTRE_HIGH[axis] - p[axis]) / travel, _CENTRE_HIGH[axis]
                else:
                    continue
                if fraction < first:
                    first, first_axis, face = max(fraction, 0.0), axis, limit
            if first_axis < 0:
                break
            x += vel[k, 0] * DT * remaining * first
            y += vel[k, 1] * DT * remaining * first
            if first_axis == 0:
                x = face
            else:
                y = face
            remaining *= 1.0 - first
            _bounce(vel, spin, k, first_axis, 1.0 if face == _CENTRE_LOW[first_axis] else -1.0)
        end[k, 0] = min(max(x + vel[k, 0] * DT * remaining, _CENTRE_LOW[0]), _CENTRE_HIGH[0])
        end[k, 1] = min(max(y + vel[k, 1] * DT * remaining, _CENTRE_LOW[1]), _CENTRE_HIGH[1])


def resolve_discrete_contacts(pos: np.ndarray, vel: np.ndarray, spin: np.ndarray) -> None:
    """Contacts at the start of a step: pucks within the walls' skin lose their approach.

    ``vel`` (..., 2) and ``spin`` (...) must be contiguous; they are updated in place.
    """
    _discrete(pos.reshape(-1, 2), vel.reshape(-1, 2), spin.reshape(-1))


def advance_with_impacts(start: np.ndarray, vel: np.ndarray, spin: np.ndarray) -> np.ndarray:
    """Move pucks from ``start`` for one step at ``vel``, bouncing at the moment they touch a face.

    ``vel`` and ``spin`` (contiguous) are updated in place for the pucks that hit; returns the end
    positions. A puck that starts beyond a face (pushed there by a puck contact) is put back on it.
    """
    end = np.empty_like(start)
    _advance(np.ascontiguousarray(start).reshape(-1, 2), vel.reshape(-1, 2), spin.reshape(-1), end.reshape(-1, 2))
    return end
