"""Wall impacts within a step (Box2D's time of impact), over all worlds at once.

Box2D treats the walls in two ways. A puck within the walls' skin (``POLYGON_SKIN``) at the start of a step is
in discrete contact, solved with the other contacts of its island before it moves
(:mod:`physlearn.world.contacts`). Then Box2D sweeps every puck from where it started the step to where it ended
it (after the position correction): a puck that would cross a face stops where it touches (centre
``PUCK_RADIUS`` from the face), bounces there, and travels the rest of the step with its new velocity, so it never
penetrates. This module is that sweep.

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
#: Distance from a puck's centre to its wall contact point at an impact. Box2D puts the contact point halfway
#: between the circle's surface and the polygon's skin (b2WorldManifold): ``(d + PUCK_RADIUS - POLYGON_SKIN) / 2``
#: for a centre ``d`` from the face, a little inside the rim. At an impact the centre is ``PUCK_RADIUS`` from the
#: face (a discrete contact in the skin is solved where the puck is: :mod:`physlearn.world.contacts`). Checked
#: against the reference's bounces: the tangential velocity a first bounce keeps gives the arm to 1e-5 m.
CONTACT_ARM = PUCK_RADIUS - POLYGON_SKIN / 2
#: Moment of inertia of a solid disc per unit mass.
_INERTIA_PER_MASS = PUCK_RADIUS**2 / 2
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
def _bounce(vel, spin, k, axis, normal, arm):
    """One wall contact impulse on puck ``k`` along ``axis`` (normal +1 or -1) at contact arm ``arm``, if it approaches.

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
    slip = vel[k, tangent] + _SPIN_SIGN[axis] * spin[k] * normal * arm
    limit = PUCK_WALL_FRICTION * normal_impulse
    # Tangential effective mass per unit mass at the contact point: 1 / (1 + arm^2 m / I).
    tangent_mass_fraction = 1.0 / (1.0 + arm * arm / _INERTIA_PER_MASS)
    tangent_impulse = min(max(-slip * tangent_mass_fraction, -limit), limit)
    vel[k, axis] += normal_impulse * normal
    vel[k, tangent] += tangent_impulse
    spin[k] += _SPIN_SIGN[axis] * normal * tangent_impulse * (arm / _INERTIA_PER_MASS)


@njit(cache=True)
def _advance(start, displacement, vel, spin, end):
    for k in range(start.shape[0]):
        x = min(max(start[k, 0], _CENTRE_LOW[0]), _CENTRE_HIGH[0])
        y = min(max(start[k, 1], _CENTRE_LOW[1]), _CENTRE_HIGH[1])
        dx, dy = displacement[k, 0], displacement[k, 1]
        remaining = 1.0
        for _ in range(MAX_IMPACTS):
            p = (x, y)
            d = (dx, dy)
            first, first_axis, face = 2.0, -1, 0.0
            for axis in range(2):
                target = p[axis] + d[axis]
                if target < _CENTRE_LOW[axis]:
                    fraction, limit = (_CENTRE_LOW[axis] - p[axis]) / d[axis], _CENTRE_LOW[axis]
                elif target > _CENTRE_HIGH[axis]:
                    fraction, limit = (_CENTRE_HIGH[axis] - p[axis]) / d[axis], _CENTRE_HIGH[axis]
                else:
                    continue
                if fraction < first:
                    first, first_axis, face = max(fraction, 0.0), axis, limit
            if first_axis < 0:
                break
            x += dx * first
            y += dy * first
            if first_axis == 0:
                x = face
            else:
                y = face
            remaining *= 1.0 - first
            _bounce(vel, spin, k, first_axis, 1.0 if face == _CENTRE_LOW[first_axis] else -1.0, CONTACT_ARM)
            # After the impact the puck travels the rest of the step with its new velocity.
            dx, dy = vel[k, 0] * DT * remaining, vel[k, 1] * DT * remaining
        end[k, 0] = min(max(x + dx, _CENTRE_LOW[0]), _CENTRE_HIGH[0])
        end[k, 1] = min(max(y + dy, _CENTRE_LOW[1]), _CENTRE_HIGH[1])


def advance_along(start: np.ndarray, end: np.ndarray, vel: np.ndarray, spin: np.ndarray) -> np.ndarray:
    """Move pucks along the straight paths from ``start`` to ``end`` (Box2D's sweep of a step), bouncing at impact.

    A puck whose path crosses a face stops where it touches it, bounces with ``vel`` (updated in place with
    ``spin``), and travels the rest of the step with its new velocity; returns the end positions. Box2D sweeps a
    step from where a body started to where it ended after the position correction, which is why the path is
    given as its two ends.
    """
    out = np.empty_like(start)
    _advance(
        np.ascontiguousarray(start).reshape(-1, 2),
        np.ascontiguousarray(end - start).reshape(-1, 2),
        vel.reshape(-1, 2),
        spin.reshape(-1),
        out.reshape(-1, 2),
    )
    return out
