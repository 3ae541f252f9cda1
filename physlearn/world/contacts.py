"""The contact solve of one step, as the reference's Box2D (Box2DWeb 2.1a) does it, over all worlds at once.

The reference steps ``b2World.Step(1/60, 3, 3)``. For the pucks that is, per step:

1. **Contacts** are found at the step's start: two pucks touching (centres at most ``2 PUCK_RADIUS`` apart), or
   a puck within the walls' skin (centre within ``PUCK_RADIUS + POLYGON_SKIN`` of a face).
2. **Islands**: bodies linked by contacts are solved together. Box2D seeds them from its body list (the last
   created first: puck D, C, B, A) and walks each body's contacts newest first, so that is the order of the
   constraints in the sequential-impulse solver; here a contact's age is when it began touching (Box2D's
   contact objects are born a little earlier, when their bounding boxes start to overlap).
3. **Velocities** (b2ContactSolver): each constraint is warm-started with the impulses it ended the last step
   with, if it touched then; a contact approaching faster than 1 m/s gets the restitution bias; then 3
   iterations, each solving every constraint's friction (bounded by mu times its normal impulse so far) before
   its normal impulse. The contact point lies halfway between the two surfaces, so its arm is a little less
   than the radius.
4. **Move** ``x += dt v`` (Box2D caps a step's travel at 2 m).
5. **Positions**: up to 3 passes push apart the bodies of each constraint that still overlap by more than the
   linear slop (Baumgarte 0.2 of the excess, at most 0.2 m, split as if every body had unit mass), stopping
   after a pass that found nothing deeper than 1.5 slops.

Box2D then sweeps each puck from its start to that end for wall impacts (time of impact), which
:func:`physlearn.world.walls.advance_along` does. Everything is compiled with numba and each world is solved on
its own, so a world's result never depends on its batch.

Arrays: ``pos``/``vel`` (M, 4, 2), ``spin`` (M, 4), ``inv_mass`` (M, 4); per world ``N_CONTACTS`` possible
contacts (the 6 puck pairs, then puck k with wall w at ``N_PAIRS + N_WALLS * k + w``) with their warm-start
impulses ``impulses`` (M, N_CONTACTS, 2: normal, tangent) and ``touch_since`` (M, N_CONTACTS), the step at
which each began touching (-1: not touching).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from physlearn.world.constants import (
    DT,
    LINEAR_SLOP,
    N_PUCKS,
    POLYGON_SKIN,
    PUCK_PUCK_FRICTION,
    PUCK_PUCK_RESTITUTION,
    PUCK_RADIUS,
    PUCK_WALL_FRICTION,
    PUCK_WALL_RESTITUTION,
    RESTITUTION_VELOCITY_THRESHOLD,
    WALL_X_MAX,
    WALL_X_MIN,
    WALL_Y_MAX,
    WALL_Y_MIN,
)

#: The solver's passes, as control_world.js calls b2World.Step(dt, 3, 3).
VELOCITY_ITERATIONS = 3
POSITION_ITERATIONS = 3
#: b2_contactBaumgarte and b2_maxLinearCorrection.
BAUMGARTE = 0.2
MAX_LINEAR_CORRECTION = 0.2
#: b2_maxTranslation: the most a body travels in one step.
MAX_TRANSLATION = 2.0
#: A position pass that finds no contact deeper than this ends the correction.
_DONE_SEPARATION = -1.5 * LINEAR_SLOP

#: The puck pairs (i < j), in index order.
PAIRS = np.array([(i, j) for i in range(N_PUCKS) for j in range(i + 1, N_PUCKS)], dtype=np.int64)
N_PAIRS = len(PAIRS)
#: The walls in the order control_world.js creates them: the boxes centred on y = 0, y = 4, x = 0, x = 6. Per
#: wall: the axis of its inner face's normal, the face's coordinate, and the normal's sign (into the arena).
WALL_AXIS = np.array([1, 1, 0, 0], dtype=np.int64)
WALL_FACE = np.array([WALL_Y_MIN, WALL_Y_MAX, WALL_X_MIN, WALL_X_MAX])
WALL_NORMAL = np.array([1.0, -1.0, 1.0, -1.0])
N_WALLS = len(WALL_AXIS)
N_CONTACTS = N_PAIRS + N_PUCKS * N_WALLS
#: Most constraints one world can have at once: every pair, and each puck against two walls (a corner).
_MAX_CONSTRAINTS = N_PAIRS + 2 * N_PUCKS
_NOT_TOUCHING = -1
#: A disc's moment of inertia per unit mass.
_INERTIA_PER_MASS = 0.5 * PUCK_RADIUS**2


@njit(cache=True)
def _cross(ax, ay, bx, by):
    return ax * by - ay * bx


@njit(cache=True)
def _contact_bodies(c):
    """Puck A (-1 for a wall) and puck B of contact ``c``; Box2D puts the polygon first in a polygon-circle pair."""
    if c < N_PAIRS:
        return PAIRS[c, 0], PAIRS[c, 1]
    return -1, (c - N_PAIRS) // N_WALLS


@njit(cache=True)
def _touching(pos, m, c):
    """Whether contact ``c`` of world ``m`` touches at ``pos`` (b2CollideCircles, b2CollidePolygonAndCircle)."""
    if c < N_PAIRS:
        i, j = PAIRS[c, 0], PAIRS[c, 1]
        dx = pos[m, j, 0] - pos[m, i, 0]
        dy = pos[m, j, 1] - pos[m, i, 1]
        return dx * dx + dy * dy <= (2 * PUCK_RADIUS) ** 2
    k, w = (c - N_PAIRS) // N_WALLS, (c - N_PAIRS) % N_WALLS
    gap = (pos[m, k, WALL_AXIS[w]] - WALL_FACE[w]) * WALL_NORMAL[w]
    return gap <= PUCK_RADIUS + POLYGON_SKIN


@njit(cache=True)
def _geometry(pos, m, c):
    """Normal (from A to B), the arms rA and rB of the contact point and the separation of contact ``c``.

    Pairs: the point halfway between the two surfaces (b2WorldManifold). Walls: halfway between the puck's
    surface and the wall's skin; a wall has no arm (it is static).
    """
    if c < N_PAIRS:
        i, j = PAIRS[c, 0], PAIRS[c, 1]
        dx = pos[m, j, 0] - pos[m, i, 0]
        dy = pos[m, j, 1] - pos[m, i, 1]
        d = math.sqrt(dx * dx + dy * dy)
        if d > 0.0:
            nx, ny = dx / d, dy / d
        else:
            nx, ny = 1.0, 0.0
        # cA = pA + R n, cB = pB - R n; the point is their midpoint.
        px = 0.5 * (pos[m, i, 0] + pos[m, j, 0])
        py = 0.5 * (pos[m, i, 1] + pos[m, j, 1])
        return (
            nx,
            ny,
            px - pos[m, i, 0],
            py - pos[m, i, 1],
            px - pos[m, j, 0],
            py - pos[m, j, 1],
            d - 2 * PUCK_RADIUS,
        )
    k, w = (c - N_PAIRS) // N_WALLS, (c - N_PAIRS) % N_WALLS
    nx, ny = (WALL_NORMAL[w], 0.0) if WALL_AXIS[w] == 0 else (0.0, WALL_NORMAL[w])
    gap = (pos[m, k, WALL_AXIS[w]] - WALL_FACE[w]) * WALL_NORMAL[w]
    arm = 0.5 * (gap + PUCK_RADIUS - POLYGON_SKIN)
    return nx, ny, 0.0, 0.0, -arm * nx, -arm * ny, gap - PUCK_RADIUS - POLYGON_SKIN


@njit(cache=True)
def _apply(vel, spin, inv_mass, m, a, b, rax, ray, rbx, rby, px, py):
    """Impulse P on B and -P on A (a wall when ``a`` < 0) at the contact's arms."""
    if a >= 0:
        vel[m, a, 0] -= inv_mass[m, a] * px
        vel[m, a, 1] -= inv_mass[m, a] * py
        spin[m, a] -= inv_mass[m, a] / _INERTIA_PER_MASS * _cross(rax, ray, px, py)
    vel[m, b, 0] += inv_mass[m, b] * px
    vel[m, b, 1] += inv_mass[m, b] * py
    spin[m, b] += inv_mass[m, b] / _INERTIA_PER_MASS * _cross(rbx, rby, px, py)


@njit(cache=True)
def _relative_velocity(vel, spin, m, a, b, rax, ray, rbx, rby):
    """Velocity of B's contact point relative to A's."""
    dvx = vel[m, b, 0] - spin[m, b] * rby
    dvy = vel[m, b, 1] + spin[m, b] * rbx
    if a >= 0:
        dvx -= vel[m, a, 0] - spin[m, a] * ray
        dvy -= vel[m, a, 1] + spin[m, a] * rax
    return dvx, dvy


@njit(cache=True)
def _island_order(touching, touch_since, m, order, island_end):
    """Constraints of world ``m`` in Box2D's island order; returns their count (islands end at ``island_end``)."""
    n = 0
    n_islands = 0
    body_seen = np.zeros(N_PUCKS, dtype=np.bool_)
    contact_seen = np.zeros(N_CONTACTS, dtype=np.bool_)
    stack = np.empty(N_PUCKS, dtype=np.int64)
    for seed in range(N_PUCKS - 1, -1, -1):
        if body_seen[seed]:
            continue
        body_seen[seed] = True
        stack[0] = seed
        depth = 1
        while depth > 0:
            depth -= 1
            body = stack[depth]
            while True:  # this body's unseen touching contacts, newest first (ties: the later index)
                best, best_since = -1, -1
                for c in range(N_CONTACTS):
                    if not touching[c] or contact_seen[c]:
                        continue
                    a, b = _contact_bodies(c)
                    if a != body and b != body:
                        continue
                    if touch_since[m, c] >= best_since:
                        best, best_since = c, touch_since[m, c]
                if best < 0:
                    break
                contact_seen[best] = True
                order[n] = best
                n += 1
                a, b = _contact_bodies(best)
                other = a if b == body else b
                if other >= 0 and not body_seen[other]:
                    body_seen[other] = True
                    stack[depth] = other
                    depth += 1
        if n_islands == 0 or island_end[n_islands - 1] != n:
            island_end[n_islands] = n
            n_islands += 1
    return n, n_islands


@njit(cache=True)
def _solve(pos, vel, spin, inv_mass, impulses, touch_since, step_index, with_pairs, end):
    n_worlds = pos.shape[0]
    order = np.empty(_MAX_CONSTRAINTS, dtype=np.int64)
    island_end = np.empty(N_PUCKS + 1, dtype=np.int64)
    geo = np.empty((_MAX_CONSTRAINTS, 6))
    masses = np.empty((_MAX_CONSTRAINTS, 2))
    bias = np.empty(_MAX_CONSTRAINTS)
    acc = np.empty((_MAX_CONSTRAINTS, 2))
    touching = np.empty(N_CONTACTS, dtype=np.bool_)
    for m in range(n_worlds):
        # 1. Contacts at the step's start; a contact that did not touch in the last step starts cold.
        for c in range(N_CONTACTS):
            touching[c] = (with_pairs or c >= N_PAIRS) and _touching(pos, m, c)
            if not touching[c]:
                touch_since[m, c] = _NOT_TOUCHING
                impulses[m, c, 0] = 0.0
                impulses[m, c, 1] = 0.0
            elif touch_since[m, c] == _NOT_TOUCHING:
                touch_since[m, c] = step_index
                impulses[m, c, 0] = 0.0
                impulses[m, c, 1] = 0.0
        n, n_islands = _island_order(touching, touch_since, m, order, island_end)
        # 3. Velocity constraints: geometry, effective masses, restitution bias, warm start.
        for s in range(n):
            c = order[s]
            a, b = _contact_bodies(c)
            nx, ny, rax, ray, rbx, rby, _ = _geometry(pos, m, c)
            geo[s, 0], geo[s, 1], geo[s, 2], geo[s, 3], geo[s, 4], geo[s, 5] = nx, ny, rax, ray, rbx, rby
            tx, ty = ny, -nx
            k_normal = inv_mass[m, b] * (1.0 + _cross(rbx, rby, nx, ny) ** 2 / _INERTIA_PER_MASS)
            k_tangent = inv_mass[m, b] * (1.0 + _cross(rbx, rby, tx, ty) ** 2 / _INERTIA_PER_MASS)
            if a >= 0:
                k_normal += inv_mass[m, a] * (1.0 + _cross(rax, ray, nx, ny) ** 2 / _INERTIA_PER_MASS)
                k_tangent += inv_mass[m, a] * (1.0 + _cross(rax, ray, tx, ty) ** 2 / _INERTIA_PER_MASS)
            masses[s, 0], masses[s, 1] = 1.0 / k_normal, 1.0 / k_tangent
            dvx, dvy = _relative_velocity(vel, spin, m, a, b, rax, ray, rbx, rby)
            approach = dvx * nx + dvy * ny
            restitution = PUCK_PUCK_RESTITUTION if a >= 0 else PUCK_WALL_RESTITUTION
            bias[s] = -restitution * approach if approach < -RESTITUTION_VELOCITY_THRESHOLD else 0.0
            acc[s, 0], acc[s, 1] = impulses[m, c, 0], impulses[m, c, 1]
        for s in range(n):
            a, b = _contact_bodies(order[s])
            nx, ny = geo[s, 0], geo[s, 1]
            px = acc[s, 0] * nx + acc[s, 1] * ny
            py = acc[s, 0] * ny - acc[s, 1] * nx
            _apply(vel, spin, inv_mass, m, a, b, geo[s, 2], geo[s, 3], geo[s, 4], geo[s, 5], px, py)
        for _ in range(VELOCITY_ITERATIONS):
            for s in range(n):
                a, b = _contact_bodies(order[s])
                nx, ny, rax, ray, rbx, rby = geo[s, 0], geo[s, 1], geo[s, 2], geo[s, 3], geo[s, 4], geo[s, 5]
                tx, ty = ny, -nx
                friction = PUCK_PUCK_FRICTION if a >= 0 else PUCK_WALL_FRICTION
                dvx, dvy = _relative_velocity(vel, spin, m, a, b, rax, ray, rbx, rby)
                limit = friction * acc[s, 0]
                new = min(max(acc[s, 1] - masses[s, 1] * (dvx * tx + dvy * ty), -limit), limit)
                step = new - acc[s, 1]
                acc[s, 1] = new
                _apply(vel, spin, inv_mass, m, a, b, rax, ray, rbx, rby, step * tx, step * ty)
                dvx, dvy = _relative_velocity(vel, spin, m, a, b, rax, ray, rbx, rby)
                new = max(acc[s, 0] - masses[s, 0] * (dvx * nx + dvy * ny - bias[s]), 0.0)
                step = new - acc[s, 0]
                acc[s, 0] = new
                _apply(vel, spin, inv_mass, m, a, b, rax, ray, rbx, rby, step * nx, step * ny)
        for s in range(n):
            impulses[m, order[s], 0], impulses[m, order[s], 1] = acc[s, 0], acc[s, 1]
        # 4. Move.
        for k in range(N_PUCKS):
            tx, ty = DT * vel[m, k, 0], DT * vel[m, k, 1]
            travel = math.sqrt(tx * tx + ty * ty)
            if travel > MAX_TRANSLATION:
                vel[m, k, 0] *= MAX_TRANSLATION / travel
                vel[m, k, 1] *= MAX_TRANSLATION / travel
            end[m, k, 0] = pos[m, k, 0] + DT * vel[m, k, 0]
            end[m, k, 1] = pos[m, k, 1] + DT * vel[m, k, 1]
        # 5. Positions, island by island.
        first = 0
        for isl in range(n_islands):
            last = island_end[isl]
            for _ in range(POSITION_ITERATIONS):
                deepest = 0.0
                for s in range(first, last):
                    c = order[s]
                    a, b = _contact_bodies(c)
                    nx, ny, _, _, _, _, separation = _geometry(end, m, c)
                    deepest = min(deepest, separation)
                    correction = min(max(BAUMGARTE * (separation + LINEAR_SLOP), -MAX_LINEAR_CORRECTION), 0.0)
                    # Unit masses: a pair splits the push evenly, a puck against a wall takes all of it.
                    push = -correction * (0.5 if a >= 0 else 1.0)
                    if a >= 0:
                        end[m, a, 0] -= push * nx
                        end[m, a, 1] -= push * ny
                    end[m, b, 0] += push * nx
                    end[m, b, 1] += push * ny
                if deepest > _DONE_SEPARATION:
                    break
            first = last


def solve_contacts(
    pos: np.ndarray,
    vel: np.ndarray,
    spin: np.ndarray,
    inv_mass: np.ndarray,
    impulses: np.ndarray,
    touch_since: np.ndarray,
    step_index: int,
    with_pairs: bool = True,
) -> np.ndarray:
    """One step's contact solve and move from ``pos``; returns where the pucks end before the wall sweep.

    ``vel`` and ``spin`` (contiguous) are solved in place, ``impulses`` and ``touch_since`` updated for the next
    step. ``with_pairs=False`` leaves the puck pairs out (a caller that knows no two pucks touch).
    """
    end = np.empty_like(pos)
    _solve(np.ascontiguousarray(pos), vel, spin, inv_mass, impulses, touch_since, np.int64(step_index), with_pairs, end)
    return end
