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
_MID = (_CENTRE_LOW + _CENTRE_HIGH) / 2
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


def _normals_and_gaps(pos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per axis, the normal sign of the nearer wall (+1 pushes towards higher values) and the centre's gap beyond contact."""
    normal = np.where(pos < _MID, 1.0, -1.0)
    gap = np.where(normal > 0, pos - _CENTRE_LOW, _CENTRE_HIGH - pos)
    return normal, gap


def _bounce(vel: np.ndarray, spin: np.ndarray, normal: np.ndarray, active: np.ndarray) -> None:
    """Apply wall contact impulses in place where ``active`` (..., 2) and the puck approaches.

    Normal: the approach speed is reversed times restitution, or stopped when slower than the
    threshold. Tangent: friction drives the rim's slip towards zero, bounded by mu times the
    normal impulse; it changes both the tangential velocity and the spin.
    Impulses are per unit mass, so masses cancel.
    """
    normal_speed = vel * normal
    active = active & (normal_speed < 0)
    if not active.any():
        return
    new_normal_speed = np.where(-normal_speed > RESTITUTION_VELOCITY_THRESHOLD, -PUCK_WALL_RESTITUTION * normal_speed, 0.0)
    normal_impulse = np.where(active, new_normal_speed - normal_speed, 0.0)
    tangent_vel = vel[..., ::-1]
    slip = tangent_vel + _SPIN_SIGN * spin[..., None] * normal * CONTACT_ARM
    limit = PUCK_WALL_FRICTION * normal_impulse
    tangent_impulse = np.clip(-slip * _TANGENT_MASS_FRACTION, -limit, limit)
    vel += normal_impulse * normal + tangent_impulse[..., ::-1]
    spin += (_SPIN_SIGN * normal * tangent_impulse).sum(axis=-1) * (CONTACT_ARM / _INERTIA_PER_MASS)


def resolve_discrete_contacts(pos: np.ndarray, vel: np.ndarray, spin: np.ndarray) -> None:
    """Contacts at the start of a step: pucks within the walls' skin lose their approach (in place)."""
    normal, gap = _normals_and_gaps(pos)
    _bounce(vel, spin, normal, gap < POLYGON_SKIN)


def advance_with_impacts(start: np.ndarray, vel: np.ndarray, spin: np.ndarray, max_impacts: int = 3) -> np.ndarray:
    """Move pucks from ``start`` for one step at ``vel``, bouncing at the moment they touch a face.

    ``vel`` and ``spin`` are updated in place for the pucks that hit; returns the end positions.
    A puck that starts beyond a face (pushed there by a puck contact) is put back on it.
    """
    end = start + vel * DT
    below, above = end < _CENTRE_LOW, end > _CENTRE_HIGH
    if not (below.any() or above.any()):
        return end
    end = end.copy()
    hit_pucks = np.nonzero((below | above).any(axis=-1).reshape(-1))[0]
    flat_end = end.reshape(-1, 2)
    flat_vel = vel.reshape(-1, 2)
    flat_spin = spin.reshape(-1)
    pos = np.clip(start.reshape(-1, 2)[hit_pucks], _CENTRE_LOW, _CENTRE_HIGH)
    v = flat_vel[hit_pucks]
    w = flat_spin[hit_pucks]
    remaining = np.ones(len(hit_pucks))
    for _ in range(max_impacts):
        travel = v * (DT * remaining[:, None])
        target = pos + travel
        crossing = (target < _CENTRE_LOW) | (target > _CENTRE_HIGH)
        if not crossing.any():
            pos = target
            remaining[:] = 0.0
            break
        face = np.where(target < _CENTRE_LOW, _CENTRE_LOW, _CENTRE_HIGH)
        with np.errstate(divide="ignore", invalid="ignore"):
            fraction = np.where(crossing, (face - pos) / travel, np.inf)
        first = fraction.min(axis=-1)
        impacting = np.isfinite(first)
        first = np.where(impacting, np.clip(first, 0.0, 1.0), 1.0)
        pos = pos + travel * first[:, None]
        hit_axis = crossing & (fraction <= first[:, None])
        pos = np.where(hit_axis, face, pos)
        remaining = remaining * (1.0 - first)
        normal = np.where(face == _CENTRE_LOW, 1.0, -1.0)
        _bounce(v, w, normal, hit_axis)
    else:
        pos = np.clip(pos + v * (DT * remaining[:, None]), _CENTRE_LOW, _CENTRE_HIGH)
    flat_end[hit_pucks] = pos
    flat_vel[hit_pucks] = v
    flat_spin[hit_pucks] = w
    return end
