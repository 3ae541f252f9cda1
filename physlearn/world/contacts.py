"""The contact solve of one step, as the reference's Box2D (Box2DWeb 2.1a) does it, over all worlds at once.

The reference steps ``b2World.Step(1/60, 3, 3)``. For the pucks that is, per step:

1. **Contacts** are found at the step's start: two pucks touching (centres at most ``2 PUCK_RADIUS`` apart), or
   a puck within the walls' skin (centre within ``PUCK_RADIUS + POLYGON_SKIN`` of a face).
2. **Islands**: bodies linked by contacts are solved together. Box2D seeds them from its body list (the last
   created first: puck D, C, B, A) and walks each body's contacts newest first, so that is the order of the
   constraints in the sequential-impulse solver. A contact is born when the two bodies' *fat* bounding boxes
   start to overlap and dies when they part (the broad phase, b2DynamicTree as Box2DWeb has it: a box is
   fattened by 0.1 m plus twice the step's travel on each side whenever the body's swept box leaves it), so that
   is emulated too, for the order alone.
3. **Velocities** (b2ContactSolver): each constraint is warm-started with the impulses it ended the last step
   with, if it touched then; a contact approaching faster than 1 m/s gets the restitution bias; then 3
   iterations, each solving every constraint's friction (bounded by mu times its normal impulse so far) before
   its normal impulse. The contact point lies halfway between the two surfaces, so its arm is a little less
   than the radius.
4. **Move** ``x += dt v`` (Box2D caps a step's travel at 2 m).
5. **Positions**: up to 3 passes push apart the bodies of each constraint that still overlap by more than the
   linear slop (Baumgarte 0.2 of the excess, at most 0.2 m, split as if every body had unit mass), stopping
   after a pass that found nothing deeper than 1.5 slops.

6. **Wall impacts** (b2World.SolveTOI): each puck is swept from its start to that end; the earliest impact with a
   wall moves the puck back to that moment (its centre then ``PUCK_RADIUS`` from the face, found by Box2D's
   root finder) with the pucks touching it, the island's contacts are solved again there, and the island's pucks
   travel the rest of the step with their new velocities; then the next impact.

Everything is compiled with numba and each world is solved on its own, so a world's result never depends on its
batch.

Arrays: ``pos``/``vel`` (M, 4, 2), ``spin`` (M, 4), ``inv_mass`` (M, 4); per world ``N_CONTACTS`` possible
contacts (the 6 puck pairs, then puck k with wall w at ``N_PAIRS + N_WALLS * k + w``), whose state between
steps is a :class:`ContactState`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from physlearn.world.constants import (
    ARENA_HEIGHT,
    ARENA_WIDTH,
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
    WALL_HALF_THICKNESS,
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
#: Box2D's TOI solve corrects positions harder (k_toiBaumgarte), and its root finder's limits.
_TOI_BAUMGARTE = 0.75
_TOI_MAX_ITERATIONS = 1000
_TOI_ROOT_ITERATIONS = 50
#: Impacts solved per world and step at most (Box2D loops until none is left; a corner takes two).
_MAX_IMPACTS_PER_STEP = 16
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
#: No contact object for this pair (its fat boxes do not overlap).
NO_CONTACT = -1
#: b2_aabbExtension and b2_aabbMultiplier: how much the broad phase fattens a body's bounding box.
AABB_EXTENSION = 0.1
AABB_MULTIPLIER = 2.0
#: The walls' boxes (x0, y0, x1, y1), fattened once when they are created.
WALL_BOXES = np.array(
    [
        (
            0.0 - AABB_EXTENSION,
            -WALL_HALF_THICKNESS - AABB_EXTENSION,
            ARENA_WIDTH + AABB_EXTENSION,
            WALL_Y_MIN + AABB_EXTENSION,
        ),
        (
            0.0 - AABB_EXTENSION,
            WALL_Y_MAX - AABB_EXTENSION,
            ARENA_WIDTH + AABB_EXTENSION,
            ARENA_HEIGHT + WALL_HALF_THICKNESS + AABB_EXTENSION,
        ),
        (
            -WALL_HALF_THICKNESS - AABB_EXTENSION,
            0.0 - AABB_EXTENSION,
            WALL_X_MIN + AABB_EXTENSION,
            ARENA_HEIGHT + AABB_EXTENSION,
        ),
        (
            WALL_X_MAX - AABB_EXTENSION,
            0.0 - AABB_EXTENSION,
            ARENA_WIDTH + WALL_HALF_THICKNESS + AABB_EXTENSION,
            ARENA_HEIGHT + AABB_EXTENSION,
        ),
    ]
)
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
def _island_order(touching, created, m, order, island_end):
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
                    if created[m, c] > best_since:
                        best, best_since = c, created[m, c]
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
def _contact_index(p, q):
    """The contact between proxies ``p`` and ``q`` (0-3 pucks, 4-7 walls); -1 for two walls."""
    if p > q:
        p, q = q, p
    if q < N_PUCKS:
        return p * (2 * N_PUCKS - p - 1) // 2 + (q - p - 1)
    if p >= N_PUCKS:
        return -1
    return N_PAIRS + N_WALLS * p + (q - N_PUCKS)


@njit(cache=True)
def _box(fat, m, p, i):
    """Coordinate ``i`` (x0, y0, x1, y1) of proxy ``p``'s fat box."""
    return fat[m, p, i] if p < N_PUCKS else WALL_BOXES[p - N_PUCKS, i]


@njit(cache=True)
def _boxes_overlap(fat, m, p, q):
    return not (
        _box(fat, m, q, 0) > _box(fat, m, p, 2)
        or _box(fat, m, q, 1) > _box(fat, m, p, 3)
        or _box(fat, m, p, 0) > _box(fat, m, q, 2)
        or _box(fat, m, p, 1) > _box(fat, m, q, 3)
    )


@njit(cache=True)
def _find_new_contacts(fat, created, sequence, m, moved, n_moved):
    """b2ContactManager.FindNewContacts: a contact for every new overlap of a moved proxy's fat box, newest last."""
    for s in range(n_moved):
        p = moved[s]
        for q in range(N_PUCKS + N_WALLS):
            c = _contact_index(p, q) if q != p else -1
            if c >= 0 and created[m, c] == NO_CONTACT and _boxes_overlap(fat, m, p, q):
                created[m, c] = sequence[m]
                sequence[m] += 1


@njit(cache=True)
def _synchronize(fat, m, k, x0, y0, x1, y1):
    """b2Body.SynchronizeFixtures for puck ``k`` swept from (x0, y0) to (x1, y1); returns whether its proxy moved.

    Box2DWeb's b2DynamicTree.MoveProxy: a swept box that leaves the fat box is fattened by the extension plus
    the multiplier times the travel, on both sides of each axis.
    """
    lx, ly = min(x0, x1) - PUCK_RADIUS, min(y0, y1) - PUCK_RADIUS
    ux, uy = max(x0, x1) + PUCK_RADIUS, max(y0, y1) + PUCK_RADIUS
    if fat[m, k, 0] <= lx and fat[m, k, 1] <= ly and ux <= fat[m, k, 2] and uy <= fat[m, k, 3]:
        return False
    ex = AABB_EXTENSION + AABB_MULTIPLIER * abs(x1 - x0)
    ey = AABB_EXTENSION + AABB_MULTIPLIER * abs(y1 - y0)
    fat[m, k, 0], fat[m, k, 1], fat[m, k, 2], fat[m, k, 3] = lx - ex, ly - ey, ux + ex, uy + ey
    return True


@njit(cache=True)
def _broad_phase_start(pos, fat, created, sequence, fresh, m):
    """The broad phase at a step's start: a fresh world's proxies created and their contacts found (as b2World.Step
    does after bodies are made), then contacts whose fat boxes parted destroyed (b2ContactManager.Collide)."""
    if fresh[m]:
        moved = np.arange(N_PUCKS + N_WALLS)
        for k in range(N_PUCKS):
            fat[m, k, 0] = pos[m, k, 0] - PUCK_RADIUS - AABB_EXTENSION
            fat[m, k, 1] = pos[m, k, 1] - PUCK_RADIUS - AABB_EXTENSION
            fat[m, k, 2] = pos[m, k, 0] + PUCK_RADIUS + AABB_EXTENSION
            fat[m, k, 3] = pos[m, k, 1] + PUCK_RADIUS + AABB_EXTENSION
        created[m, :] = NO_CONTACT
        _find_new_contacts(fat, created, sequence, m, moved, len(moved))
        fresh[m] = False
    for c in range(N_CONTACTS):
        if created[m, c] == NO_CONTACT:
            continue
        if c < N_PAIRS:
            p, q = PAIRS[c, 0], PAIRS[c, 1]
        else:
            p, q = (c - N_PAIRS) // N_WALLS, N_PUCKS + (c - N_PAIRS) % N_WALLS
        if not _boxes_overlap(fat, m, p, q):
            created[m, c] = NO_CONTACT


@njit(cache=True)
def _solve(pos, vel, spin, inv_mass, impulses, created, fat, sequence, fresh, with_pairs, end):
    n_worlds = pos.shape[0]
    order = np.empty(_MAX_CONSTRAINTS, dtype=np.int64)
    island_end = np.empty(N_PUCKS + 1, dtype=np.int64)
    geo = np.empty((_MAX_CONSTRAINTS, 6))
    masses = np.empty((_MAX_CONSTRAINTS, 2))
    bias = np.empty(_MAX_CONSTRAINTS)
    acc = np.empty((_MAX_CONSTRAINTS, 2))
    touching = np.empty(N_CONTACTS, dtype=np.bool_)
    moved = np.empty(N_PUCKS, dtype=np.int64)
    for m in range(n_worlds):
        # 1. Contacts at the step's start; one that does not touch keeps no impulses (its manifold is empty).
        _broad_phase_start(pos, fat, created, sequence, fresh, m)
        for c in range(N_CONTACTS):
            touching[c] = (with_pairs or c >= N_PAIRS) and _touching(pos, m, c)
            if touching[c] and created[m, c] == NO_CONTACT:
                # Touching shapes always have overlapping fat boxes in Box2D; a state written from outside (an
                # observed frame) may not have its contact yet.
                created[m, c] = sequence[m]
                sequence[m] += 1
            if not touching[c]:
                impulses[m, c, 0] = 0.0
                impulses[m, c, 1] = 0.0
        n, n_islands = _island_order(touching, created, m, order, island_end)
        # 3. Velocity constraints: geometry, effective masses, restitution bias, warm start, iterations.
        _init_constraints(pos, vel, spin, inv_mass, impulses, m, order, n, geo, masses, bias, acc)
        for s in range(n):
            a, b = _contact_bodies(order[s])
            nx, ny = geo[s, 0], geo[s, 1]
            px = acc[s, 0] * nx + acc[s, 1] * ny
            py = acc[s, 0] * ny - acc[s, 1] * nx
            _apply(vel, spin, inv_mass, m, a, b, geo[s, 2], geo[s, 3], geo[s, 4], geo[s, 5], px, py)
        _solve_velocities(vel, spin, inv_mass, m, order, n, geo, masses, bias, acc)
        for s in range(n):
            impulses[m, order[s], 0], impulses[m, order[s], 1] = acc[s, 0], acc[s, 1]
        # 4. Move.
        for k in range(N_PUCKS):
            _integrate(pos, vel, m, k, DT, end)
        # 5. Positions, island by island.
        first = 0
        for isl in range(n_islands):
            _solve_positions(end, m, order, first, island_end[isl], BAUMGARTE)
            first = island_end[isl]
        # The broad phase follows the bodies (b2World.Solve: SynchronizeFixtures, body list order, then
        # FindNewContacts).
        n_moved = 0
        for k in range(N_PUCKS - 1, -1, -1):
            if _synchronize(fat, m, k, pos[m, k, 0], pos[m, k, 1], end[m, k, 0], end[m, k, 1]):
                moved[n_moved] = k
                n_moved += 1
        _find_new_contacts(fat, created, sequence, m, moved, n_moved)
        # 6. Wall impacts.
        _solve_impacts(
            pos, end, vel, spin, inv_mass, impulses, touching, created, fat, sequence, m, order, geo, masses, bias, acc
        )


@njit(cache=True)
def _init_constraints(pos, vel, spin, inv_mass, impulses, m, order, n, geo, masses, bias, acc):
    """b2ContactSolver.Initialize: each constraint's geometry at ``pos``, masses, restitution bias and the
    impulses it starts from (the contact's stored ones)."""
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


@njit(cache=True)
def _solve_velocities(vel, spin, inv_mass, m, order, n, geo, masses, bias, acc):
    """b2ContactSolver.SolveVelocityConstraints, VELOCITY_ITERATIONS times: friction, then the normal impulse."""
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


@njit(cache=True)
def _integrate(start, vel, m, k, dt, end):
    """``end = start + dt v`` for puck ``k``, the velocity capped so that the step travels at most MAX_TRANSLATION."""
    tx, ty = dt * vel[m, k, 0], dt * vel[m, k, 1]
    if tx * tx + ty * ty > MAX_TRANSLATION * MAX_TRANSLATION:
        speed = math.sqrt(vel[m, k, 0] ** 2 + vel[m, k, 1] ** 2)
        vel[m, k, 0] *= MAX_TRANSLATION / dt / speed
        vel[m, k, 1] *= MAX_TRANSLATION / dt / speed
    end[m, k, 0] = start[m, k, 0] + dt * vel[m, k, 0]
    end[m, k, 1] = start[m, k, 1] + dt * vel[m, k, 1]


@njit(cache=True)
def _solve_positions(pos, m, order, first, last, baumgarte):
    """b2ContactSolver.SolvePositionConstraints over constraints ``order[first:last]`` (one island)."""
    for _ in range(POSITION_ITERATIONS):
        deepest = 0.0
        for s in range(first, last):
            c = order[s]
            a, b = _contact_bodies(c)
            nx, ny, _, _, _, _, separation = _geometry(pos, m, c)
            deepest = min(deepest, separation)
            correction = min(max(baumgarte * (separation + LINEAR_SLOP), -MAX_LINEAR_CORRECTION), 0.0)
            # Unit masses: a pair splits the push evenly, a puck against a wall takes all of it.
            push = -correction * (0.5 if a >= 0 else 1.0)
            if a >= 0:
                pos[m, a, 0] -= push * nx
                pos[m, a, 1] -= push * ny
            pos[m, b, 0] += push * nx
            pos[m, b, 1] += push * ny
        if deepest > _DONE_SEPARATION:
            break


@njit(cache=True)
def _wall_gap(x, y, w):
    """Distance from a centre (x, y) to wall ``w``'s face (the core shapes' distance in b2Distance)."""
    return ((x if WALL_AXIS[w] == 0 else y) - WALL_FACE[w]) * WALL_NORMAL[w]


@njit(cache=True)
def _time_of_impact(x0, y0, x1, y1, w):
    """b2TimeOfImpact of a puck swept from (x0, y0) to (x1, y1) against wall ``w``: the fraction of the sweep.

    Conservative advancement with Box2D's root finder (bisection and secant steps in turn, to 1/40 of the
    tolerance): the target distance is the puck's radius (the skin less the tolerance), or, for a puck already
    within the skin, where it is less the tolerance; 1.0 means no impact.
    """
    radius = PUCK_RADIUS + POLYGON_SKIN
    tolerance = LINEAR_SLOP
    alpha = 0.0
    target = 0.0
    for iteration in range(_TOI_MAX_ITERATIONS):
        separation = _wall_gap(x0 + alpha * (x1 - x0), y0 + alpha * (y1 - y0), w)
        if separation <= 0.0:
            return 1.0
        if iteration == 0:
            if separation > radius:
                target = max(radius - tolerance, 0.75 * radius)
            else:
                target = max(separation - tolerance, 0.02 * radius)
        if separation - target < 0.5 * tolerance:
            return 1.0 if iteration == 0 else alpha
        low, high = alpha, 1.0
        f_low = separation
        f_high = _wall_gap(x1, y1, w)
        if f_high >= target:
            return 1.0
        new_alpha = alpha
        for root in range(_TOI_ROOT_ITERATIONS):
            if root & 1:
                x = low + (target - f_low) * (high - low) / (f_high - f_low)
            else:
                x = 0.5 * (low + high)
            f = _wall_gap(x0 + x * (x1 - x0), y0 + x * (y1 - y0), w)
            if abs(f - target) < 0.025 * tolerance:
                new_alpha = x
                break
            if f > target:
                low, f_low = x, f
            else:
                high, f_high = x, f
        if new_alpha < alpha:
            break
        alpha = new_alpha
    return alpha


@njit(cache=True)
def _advance(start, end, t0, m, k, t):
    """b2Body.Advance: move puck ``k``'s sweep start to time ``t`` of the step and put the puck there."""
    if t0[k] < t and 1.0 - t0[k] > 0.0:
        alpha = (t - t0[k]) / (1.0 - t0[k])
        start[m, k, 0] = (1.0 - alpha) * start[m, k, 0] + alpha * end[m, k, 0]
        start[m, k, 1] = (1.0 - alpha) * start[m, k, 1] + alpha * end[m, k, 1]
        t0[k] = t
    end[m, k, 0] = start[m, k, 0]
    end[m, k, 1] = start[m, k, 1]


@njit(cache=True)
def _solve_impacts(
    pos, end, vel, spin, inv_mass, impulses, touching, created, fat, sequence, m, order, geo, masses, bias, acc
):
    """b2World.SolveTOI for world ``m``: wall impacts in time order, each solved with its puck's island.

    Each puck is swept from ``pos`` (its start) to ``end``; the earliest impact of any puck with any wall moves
    that puck back to the moment of impact, and the pucks touching it (and those touching them) back along
    their own sweeps to the same moment; that island's contacts are solved again there (velocities from the
    impulses the contacts ended the step's solve with, without applying them again; Box2D's TOI solve), the
    island's pucks travel the rest of the step with their new velocities, and their positions are corrected
    (Baumgarte 0.75). Then the next impact, until none is left. ``end`` holds the final positions.
    """
    start, ends = pos, end  # the sweeps' starts (advanced in time as impacts are solved) and ends
    t0 = np.zeros(N_PUCKS)
    toi = np.full(N_CONTACTS, -1.0)  # cached impact time per wall contact (-1: to compute)
    in_island = np.zeros(N_PUCKS, dtype=np.bool_)
    contact_seen = np.zeros(N_CONTACTS, dtype=np.bool_)
    queue = np.empty(N_PUCKS, dtype=np.int64)
    moved = np.empty(N_PUCKS, dtype=np.int64)
    for _ in range(_MAX_IMPACTS_PER_STEP):
        # The earliest impact over the wall contacts, the newest first on a tie (the world's contact list).
        best, best_time = -1, 1.0
        for c in range(N_PAIRS, N_CONTACTS):
            if created[m, c] == NO_CONTACT:
                continue
            k, w = (c - N_PAIRS) // N_WALLS, (c - N_PAIRS) % N_WALLS
            if toi[c] < 0.0:
                alpha = _time_of_impact(start[m, k, 0], start[m, k, 1], ends[m, k, 0], ends[m, k, 1], w)
                if 0.0 < alpha < 1.0:
                    alpha = min((1.0 - alpha) * t0[k] + alpha, 1.0)
                toi[c] = alpha
            if not 0.0 < toi[c] < 1.0:
                continue
            if toi[c] < best_time or (toi[c] == best_time and created[m, c] > created[m, best]):
                best, best_time = c, toi[c]
        if best < 0:
            break
        k = (best - N_PAIRS) // N_WALLS
        _advance(start, ends, t0, m, k, best_time)
        toi[best] = -1.0
        touching[best] = _touching(ends, m, best)
        if not touching[best]:
            continue  # as Box2D: the puck waits at the moment of impact
        # The island, breadth first from the puck; its contacts newest first.
        in_island[:] = False
        contact_seen[:] = False
        in_island[k] = True
        queue[0] = k
        head, tail, n = 0, 1, 0
        while head < tail:
            body = queue[head]
            head += 1
            while True:
                pick, pick_since = -1, -1
                for c in range(N_CONTACTS):
                    if not touching[c] or contact_seen[c]:
                        continue
                    a, b = _contact_bodies(c)
                    if (a == body or b == body) and created[m, c] > pick_since:
                        pick, pick_since = c, created[m, c]
                if pick < 0:
                    break
                contact_seen[pick] = True
                order[n] = pick
                n += 1
                a, b = _contact_bodies(pick)
                other = a if b == body else b
                if other >= 0 and not in_island[other]:
                    _advance(start, ends, t0, m, other, best_time)
                    in_island[other] = True
                    queue[tail] = other
                    tail += 1
        _init_constraints(ends, vel, spin, inv_mass, impulses, m, order, n, geo, masses, bias, acc)
        _solve_velocities(vel, spin, inv_mass, m, order, n, geo, masses, bias, acc)
        for s in range(tail):  # the rest of the step from the moment of impact
            body = queue[s]
            _integrate(start, vel, m, body, (1.0 - best_time) * DT, ends)
        _solve_positions(ends, m, order, 0, n, _TOI_BAUMGARTE)
        n_moved = 0
        for s in range(tail):
            body = queue[s]
            for c in range(N_PAIRS, N_CONTACTS):
                if (c - N_PAIRS) // N_WALLS == body:
                    toi[c] = -1.0
            if _synchronize(fat, m, body, start[m, body, 0], start[m, body, 1], ends[m, body, 0], ends[m, body, 1]):
                moved[n_moved] = body
                n_moved += 1
        _find_new_contacts(fat, created, sequence, m, moved, n_moved)


@njit(cache=True)
def _begin(before, now, fat, created, sequence, fresh, impulses):
    """Per world: the broad phase of a world made at ``before`` and stepped, in free flight, to ``now``."""
    moved = np.empty(N_PUCKS, dtype=np.int64)
    for m in range(before.shape[0]):
        fresh[m] = True
        sequence[m] = 0
        impulses[m] = 0.0
        _broad_phase_start(before, fat, created, sequence, fresh, m)
        n_moved = 0
        for k in range(N_PUCKS - 1, -1, -1):
            if _synchronize(fat, m, k, before[m, k, 0], before[m, k, 1], now[m, k, 0], now[m, k, 1]):
                moved[n_moved] = k
                n_moved += 1
        _find_new_contacts(fat, created, sequence, m, moved, n_moved)


class ContactState:
    """What a world's contacts keep between steps: each contact's impulses (what Box2D warm-starts from), the
    contact objects (their creation order) and the broad phase's fat boxes.

    ``impulses`` (M, N_CONTACTS, 2: normal, tangent), ``created`` (M, N_CONTACTS: a per-world creation number,
    NO_CONTACT for none), ``fat`` (M, 4, 4: x0, y0, x1, y1 per puck), ``sequence`` (M,) the next creation number,
    ``fresh`` (M,) worlds whose broad phase is built anew at their next step (as a new b2World's is).
    """

    def __init__(self, n_worlds: int):
        self.impulses = np.zeros((n_worlds, N_CONTACTS, 2))
        self.created = np.full((n_worlds, N_CONTACTS), NO_CONTACT, dtype=np.int64)
        self.fat = np.zeros((n_worlds, N_PUCKS, 4))
        self.sequence = np.zeros(n_worlds, dtype=np.int64)
        self.fresh = np.ones(n_worlds, dtype=np.bool_)

    def begin_after_one_step(self, before: np.ndarray, now: np.ndarray) -> None:
        """Every world's contact history as if it had been made at ``before`` (M, 4, 2) and had taken one step, in
        free flight, to ``now``: the state a world has at its first recorded frame, which a replay that starts
        from that frame needs so that its contacts are born in the world's order."""
        _begin(
            np.ascontiguousarray(before, dtype=np.float64),
            np.ascontiguousarray(now, dtype=np.float64),
            self.fat,
            self.created,
            self.sequence,
            self.fresh,
            self.impulses,
        )

    def forget(self, worlds: np.ndarray | slice = slice(None)) -> None:
        """``worlds`` start afresh: no impulses, no contacts, the broad phase rebuilt at their next step."""
        self.impulses[worlds] = 0.0
        self.created[worlds] = NO_CONTACT
        self.sequence[worlds] = 0
        self.fresh[worlds] = True


def solve_contacts(
    pos: np.ndarray, vel: np.ndarray, spin: np.ndarray, inv_mass: np.ndarray, state: ContactState, with_pairs: bool
) -> np.ndarray:
    """One step's contact solve, move and wall impacts from ``pos``; returns where the pucks end the step.

    ``vel`` and ``spin`` (contiguous) are solved in place and ``state`` updated for the next step.
    ``with_pairs=False`` leaves the puck pairs out of the solve (a caller that knows no two pucks touch).
    """
    end = np.empty_like(pos)
    start = np.array(pos, dtype=np.float64)  # a copy: the impact sweep advances it
    _solve(
        start,
        vel,
        spin,
        inv_mass,
        state.impulses,
        state.created,
        state.fat,
        state.sequence,
        state.fresh,
        with_pairs,
        end,
    )
    return end
