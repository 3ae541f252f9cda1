"""Puck-wall contacts, resolved in numpy as the reference Box2D simulator resolves them.

Box2D treats the walls in two ways, and both are reproduced here over all worlds at once:

* **Discrete contact.** A polygon carries a skin of ``POLYGON_SKIN``; a puck whose centre
  is within ``PUCK_RADIUS + POLYGON_SKIN`` of a wall face at the start of a step is in
  contact, and the velocity solver removes its approach (restitution above the velocity
  threshold, friction against spin) before it moves.
* **Time of impact.** A puck that would cross a face during the step stops where it touches
  (centre ``PUCK_RADIUS`` from the face), bounces there, and travels the rest of the step
  with its new velocity, so it never penetrates.

Arrays are laid out per axis: ``(..., 2)`` where index 0 is the x walls (left/right) and 1 the
y walls (bottom/top). A puck is near at most one wall per axis, so one signed normal per axis
suffices.
"""

from __future__ import annotations

import numpy as np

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

#: Lowest and highest centre coordinate per axis: the faces, offset by one radius.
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


def _bounce(vel: np.ndarray, spin: np.ndarray, normal: np.ndarray, active: np.ndarray) -> None:
    """Apply wall contact impulses in place to pucks (n, 2) where ``active`` and approaching.

    Normal: the approach speed is reversed times restitution, or stopped when slower than the
    threshold. Tangent: friction drives the contact point's slip towards zero, bounded by mu
    times the normal impulse; it changes both the tangential velocity and the spin.
    Impulses are per unit mass, so masses cancel.
    """
    normal_speed = vel * normal
    active = active & (normal_speed < 0)
    if not active.any():
        return
    new_normal_speed = np.where(-normal_speed > RESTITUTION_VELOCITY_THRESHOLD, -PUCK_WALL_RESTITUTION * normal_speed, 0.0)
    normal_impulse = np.where(active, new_normal_speed - normal_speed, 0.0)
    slip = vel[:, ::-1] + _SPIN_SIGN * spin[:, None] * normal * CONTACT_ARM
    limit = PUCK_WALL_FRICTION * normal_impulse
    tangent_impulse = np.minimum(np.maximum(-slip * _TANGENT_MASS_FRACTION, -limit), limit)
    vel += normal_impulse * normal + tangent_impulse[:, ::-1]
    spin_kick = _SPIN_SIGN * normal * tangent_impulse
    spin += (spin_kick[:, 0] + spin_kick[:, 1]) * (CONTACT_ARM / _INERTIA_PER_MASS)


def resolve_discrete_contacts(pos: np.ndarray, vel: np.ndarray, spin: np.ndarray) -> None:
    """Contacts at the start of a step: pucks within the walls' skin lose their approach.

    ``vel`` (..., 2) and ``spin`` (...) must be contiguous; they are updated in place for the
    few pucks in contact.
    """
    flat_pos = pos.reshape(-1, 2)
    near_low = flat_pos < _CENTRE_LOW + POLYGON_SKIN
    near_high = flat_pos > _CENTRE_HIGH - POLYGON_SKIN
    in_contact = near_low | near_high
    touching = np.nonzero(in_contact[:, 0] | in_contact[:, 1])[0]
    if len(touching) == 0:
        return
    flat_vel, flat_spin = vel.reshape(-1, 2), spin.reshape(-1)
    v, w = flat_vel[touching], flat_spin[touching]
    _bounce(v, w, np.where(near_low[touching], 1.0, -1.0), in_contact[touching])
    flat_vel[touching] = v
    flat_spin[touching] = w


def advance_with_impacts(start: np.ndarray, vel: np.ndarray, spin: np.ndarray, max_impacts: int = 3) -> np.ndarray:
    """Move pucks from ``start`` for one step at ``vel``, bouncing at the moment they touch a face.

    ``vel`` and ``spin`` (contiguous) are updated in place for the pucks that hit; returns the
    end positions. A puck that starts beyond a face (pushed there by a puck contact) is put back
    on it. Only the few pucks that hit a wall this step are worked on.
    """
    end = start + vel * DT
    flat_end = end.reshape(-1, 2)
    outside = (flat_end < _CENTRE_LOW) | (flat_end > _CENTRE_HIGH)
    hit_pucks = np.nonzero(outside[:, 0] | outside[:, 1])[0]
    if len(hit_pucks) == 0:
        return end
    flat_vel, flat_spin = vel.reshape(-1, 2), spin.reshape(-1)
    pos = np.minimum(np.maximum(start.reshape(-1, 2)[hit_pucks], _CENTRE_LOW), _CENTRE_HIGH)
    v, w = flat_vel[hit_pucks], flat_spin[hit_pucks]
    remaining = np.ones((len(hit_pucks), 1))
    for _ in range(max_impacts):
        travel = v * (DT * remaining)
        target = pos + travel
        below, above = target < _CENTRE_LOW, target > _CENTRE_HIGH
        crossing = below | above
        if not crossing.any():
            break
        face = np.where(below, _CENTRE_LOW, _CENTRE_HIGH)
        fraction = np.divide(face - pos, travel, out=np.full_like(travel, np.inf), where=crossing)
        first = np.minimum(np.maximum(np.minimum(fraction[:, :1], fraction[:, 1:]), 0.0), 1.0)
        hit_axis = crossing & (fraction <= first)
        pos = np.where(hit_axis, face, pos + travel * first)
        remaining = remaining * (1.0 - first)
        _bounce(v, w, np.where(below, 1.0, -1.0), hit_axis)
    flat_end[hit_pucks] = np.minimum(np.maximum(pos + v * (DT * remaining), _CENTRE_LOW), _CENTRE_HIGH)
    flat_vel[hit_pucks] = v
    flat_spin[hit_pucks] = w
    return end
