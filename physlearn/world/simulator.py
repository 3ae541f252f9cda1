"""The batched simulator: M pucks worlds side by side in one pymunk Space.

One frame of all worlds costs one Chipmunk step plus a few numpy operations and compiled loops,
whatever M is. pymunk resolves only puck-puck contacts; forces, damping, the cursor, dragging and
the walls are computed over all worlds at once (see :mod:`physlearn.world.forces` and
:mod:`physlearn.world.walls`).

Box2D and Chipmunk order a step differently. Box2D: ``v += dt F/m``; damping; solve contacts
at the current positions; ``x += dt v``. Chipmunk: ``x += dt v``; find contacts there; solve.
To get Box2D's order from Chipmunk, each frame the bodies are placed at ``x - dt u`` with
velocity ``u`` (forces and damping already applied), so Chipmunk's own position update lands
them on ``x`` where it finds and solves the contacts; numpy then performs ``x += dt v`` with the solved
velocity, pushes apart the pucks of this step's contacts that still overlap (Box2D's position correction,
:mod:`physlearn.world.position_correction`), and sweeps from the start to that end for wall impacts, bouncing at
the moment of impact (Box2D's time of impact).

A puck once held keeps the held puck's damping after it is let go (``damped``): the reference sets a grabbed
body's damping to 10 and never sets it back (control_world.js compares a frame index with an undefined length),
and its trajectories show released pucks slowing by 1 - 10/60 per step.

Per frame: physics step; move the cursor; click handling (first frame of an action); record the
frame; the drag impulse on the held puck (docs/world.md, "Order within a frame": the reference
trajectories show the cursor already moved and a grabbed puck already held in the
frame of the action, so the cursor move and the click come before the record.)
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pymunk
import pymunk.batch
from numba import njit

from physlearn.world import walls
from physlearn.world.constants import (
    CURSOR_START,
    DRAG_IMPULSE_GAIN,
    DT,
    FRAMES_PER_ACTION,
    FREE_DAMPING,
    GRAB_RADIUS,
    HELD_DAMPING,
    LINEAR_SLOP,
    N_PUCKS,
    PUCK_PUCK_FRICTION,
    PUCK_PUCK_RESTITUTION,
    PUCK_RADIUS,
    RESTITUTION_VELOCITY_THRESHOLD,
)
from physlearn.world.cursor import Action, move_cursors
from physlearn.world.forces import pair_accelerations
from physlearn.world.layout import CURSOR, FRAME_SIZE, HELD, POS, VEL, pack_frames, puck_view
from physlearn.world.position_correction import correct_puck_overlaps
from physlearn.world.setups import WorldSetup, setup_batch_arrays
from physlearn.world.start_states import StartState

#: Where pymunk places world 0, and how far apart worlds sit (along x, then in rows along y) so
#: that pucks of different worlds never meet. Every world's pymunk coordinates lie in the same
#: binade [1024, 2048) and the spacing is a multiple of that binade's ulp, so Chipmunk's
#: arithmetic is exactly translation-invariant: a world computes bit for bit the same frames
#: whatever its index and however many worlds share the Space. One exception remains: when three
#: or more pucks of a world touch at once, Chipmunk solves their contacts in the order its
#: spatial index finds them, which can depend on the other worlds; the results then differ in the
#: last bits (seen in 3 of 192 worlds over 1800 frames, from frame 1525 on) and chaos grows that.
PYMUNK_ORIGIN = 1024.0
WORLD_SPACING = 8.0
WORLDS_PER_ROW = 128
MAX_WORLDS = WORLDS_PER_ROW * WORLDS_PER_ROW
NOTHING_HELD = -1
#: Chipmunk's spatial hash (cell size about a puck's diameter) rather than its default tree.
HASH_CELL = 2 * PUCK_RADIUS
HASH_CELLS_PER_PUCK = 16
#: Fraction of a puck overlap Chipmunk leaves uncorrected after one second: all of it. Chipmunk's correction (a
#: bias velocity from the overlap before the move, applied on the next step) is off; Box2D's, after the move, is
#: :mod:`physlearn.world.position_correction`. Chipmunk's pushed every colliding pair apart by a fifth of its overlap
#: at detection, which Box2D does not (passive agreement 50 -> 60 frames when it went).
PUCK_OVERLAP_BIAS = 1.0
#: Velocity iterations of the contact solve: control_world.js steps Box2D with b2World.Step(dt, 3, 3).
VELOCITY_ITERATIONS = 3
#: Chipmunk multiplies the two shapes' friction and elasticity; each puck carries the square root.
_SHAPE_FRICTION = float(np.sqrt(PUCK_PUCK_FRICTION))
_SHAPE_ELASTICITY = float(np.sqrt(PUCK_PUCK_RESTITUTION))
_STATE_FIELDS = (
    pymunk.batch.BodyFields.POSITION | pymunk.batch.BodyFields.VELOCITY | pymunk.batch.BodyFields.ANGULAR_VELOCITY
)
_LAYOUT = pymunk.batch.get_body_layout(_STATE_FIELDS)
_POS_COLS = slice(_LAYOUT[pymunk.batch.BodyFields.POSITION][0], _LAYOUT[pymunk.batch.BodyFields.POSITION][0] + 2)
_VEL_COLS = slice(_LAYOUT[pymunk.batch.BodyFields.VELOCITY][0], _LAYOUT[pymunk.batch.BodyFields.VELOCITY][0] + 2)
_SPIN_COL = _LAYOUT[pymunk.batch.BodyFields.ANGULAR_VELOCITY][0]
_RECORD_SIZE = _LAYOUT.float_stride
_PARKED = np.array([[1.5, 1.2], [4.5, 1.2], [1.5, 2.8], [4.5, 2.8]])
#: Box2D's linear damping per step: v *= max(0, 1 - dt c).
_FREE_DAMPING_FACTOR = max(0.0, 1.0 - DT * FREE_DAMPING)
_HELD_DAMPING_FACTOR = max(0.0, 1.0 - DT * HELD_DAMPING)
#: Row k is the held flags while puck k is held; the last row (index NOTHING_HELD) is all zero.
_HELD_ONE_HOT = np.vstack([np.eye(N_PUCKS), np.zeros(N_PUCKS)])


@njit(cache=True)
def _mark_slow_contacts(pos, vel, elastic) -> bool:
    """Clear ``elastic`` (M, 4) for pucks in a contact approaching at <= 1 m/s; returns whether any pair touches."""
    touching = False
    contact = (2 * PUCK_RADIUS) ** 2
    for m in range(pos.shape[0]):
        for i in range(N_PUCKS):
            for j in range(i + 1, N_PUCKS):
                dx = pos[m, j, 0] - pos[m, i, 0]
                dy = pos[m, j, 1] - pos[m, i, 1]
                r2 = dx * dx + dy * dy
                if r2 >= contact:
                    continue
                touching = True
                approach = -((vel[m, j, 0] - vel[m, i, 0]) * dx + (vel[m, j, 1] - vel[m, i, 1]) * dy) / np.sqrt(r2)
                if approach <= RESTITUTION_VELOCITY_THRESHOLD:
                    elastic[m, i] = False
                    elastic[m, j] = False
    return touching


class BatchedWorlds:
    """M independent pucks worlds stepped together.

    State lives in numpy arrays: ``pos``/``vel`` (M, 4, 2), ``spin`` (M, 4), ``cursor_pos``/
    ``cursor_vel`` (M, 2), ``held`` (M,) puck index or ``NOTHING_HELD``. The pymunk Space
    mirrors positions and velocities only for the contact solve.

    :meth:`step_frame` is one frame driven by actions: :meth:`physics_step`, the cursor's move, a click, the
    record, :meth:`drag_held_pucks`. A caller that drives the worlds from recorded frames instead (the oracle, the
    observer's replay) writes the state arrays above itself and calls those two public steps in the same order:
    set the pucks, cursor and held puck a frame shows, :meth:`drag_held_pucks`, then for each later frame
    :meth:`physics_step`, the frame's cursor and held puck, :meth:`drag_held_pucks`.
    """

    def __init__(self, n_worlds: int):
        if not 1 <= n_worlds <= MAX_WORLDS:
            raise ValueError(f"n_worlds must be between 1 and {MAX_WORLDS}")
        self.n_worlds = n_worlds
        #: Until a world is reset its pucks rest apart in the middle (an all-zero state would divide by zero).
        self.pos = np.tile(_PARKED, (n_worlds, 1, 1))
        self.vel = np.zeros((n_worlds, N_PUCKS, 2))
        self.spin = np.zeros((n_worlds, N_PUCKS))
        self.cursor_pos = np.tile(CURSOR_START, (n_worlds, 1)).astype(float)
        self.cursor_vel = np.zeros((n_worlds, 2))
        self.held = np.full(n_worlds, NOTHING_HELD)
        #: Pucks held at some step of this episode: they keep the held damping after they are let go (module doc).
        self.damped = np.zeros((n_worlds, N_PUCKS), dtype=bool)
        self.masses = np.ones((n_worlds, N_PUCKS))
        self.strengths = np.zeros((n_worlds, N_PUCKS, N_PUCKS))
        self.setups: list[WorldSetup | None] = [None] * n_worlds
        index = np.arange(n_worlds)
        self._offset = np.empty((n_worlds, 1, 2))
        self._offset[:, 0, 0] = PYMUNK_ORIGIN + WORLD_SPACING * (index % WORLDS_PER_ROW)
        self._offset[:, 0, 1] = PYMUNK_ORIGIN + WORLD_SPACING * (index // WORLDS_PER_ROW)
        self._elastic = np.ones((n_worlds, N_PUCKS), dtype=bool)
        self._all_elastic = True
        self._build_space()

    # -- construction -------------------------------------------------------------------

    def _build_space(self) -> None:
        space = pymunk.Space()
        space.damping = 1.0
        space.collision_slop = LINEAR_SLOP
        space.collision_bias = PUCK_OVERLAP_BIAS
        space.iterations = VELOCITY_ITERATIONS
        # The spatial hash finds a world's contacts in the same order whatever else is in the Space
        # far more often than Chipmunk's default tree (see PYMUNK_ORIGIN for the exception).
        space.use_spatial_hash(HASH_CELL, HASH_CELLS_PER_PUCK * N_PUCKS * self.n_worlds)
        self.space = space
        self._bodies: list[pymunk.Body] = [None] * (self.n_worlds * N_PUCKS)  # type: ignore[list-item]
        self._shapes: list[pymunk.Circle] = [None] * (self.n_worlds * N_PUCKS)  # type: ignore[list-item]
        for m in range(self.n_worlds):
            self._add_pucks(m)
        self._records = np.zeros((len(self._bodies), _RECORD_SIZE))
        self._set_buffer = pymunk.batch.Buffer()
        self._set_buffer.set_float_buf(self._records)
        self._get_buffer = pymunk.batch.Buffer()
        self._refresh_native_order()

    def _add_pucks(self, m: int) -> None:
        """Create world ``m``'s four bodies and add them to the Space."""
        for k in range(N_PUCKS):
            body = pymunk.Body(1.0, pymunk.moment_for_circle(1.0, 0, PUCK_RADIUS))
            body.position = tuple(self._offset[m, 0] + (1.0 + k, 1.0))
            shape = pymunk.Circle(body, PUCK_RADIUS)
            shape.friction = _SHAPE_FRICTION
            shape.elasticity = _SHAPE_ELASTICITY
            self.space.add(body, shape)
            self._bodies[m * N_PUCKS + k] = body
            self._shapes[m * N_PUCKS + k] = shape

    def _refresh_native_order(self) -> None:
        """Map pymunk's body iteration order to flat puck indices."""
        ids = pymunk.batch.Buffer()
        pymunk.batch.get_space_bodies(self.space, pymunk.batch.BodyFields.BODY_ID, ids)
        native_ids = np.frombuffer(ids.int_buf(), dtype=np.uintp)
        index_of_id = {body.id: k for k, body in enumerate(self._bodies)}
        #: _native_order[r] = flat puck index (world * 4 + puck) of the r-th record pymunk iterates.
        self._native_order = np.array([index_of_id[int(i)] for i in native_ids])
        #: _native_rank[flat puck index] = where that puck's record sits in pymunk's order.
        self._native_rank = np.argsort(self._native_order)
        #: Fresh Spaces iterate bodies in insertion order; then no reordering is needed.
        self._native_is_identity = bool((self._native_order == np.arange(len(self._bodies))).all())

    # -- resetting ----------------------------------------------------------------------

    def reset_worlds(
        self, worlds: Sequence[int] | np.ndarray, setups: Sequence[WorldSetup], starts: Sequence[StartState]
    ) -> None:
        """Give ``worlds`` new setups and start states; cursor at rest at its start, nothing held."""
        worlds = np.asarray(worlds, dtype=int)
        if not (len(worlds) == len(setups) == len(starts)):
            raise ValueError("worlds, setups and starts must have the same length")
        if len(worlds) == 0:
            return
        masses, strengths = setup_batch_arrays(setups)
        self.masses[worlds] = masses
        self.strengths[worlds] = strengths
        self.pos[worlds] = np.stack([s.pos for s in starts])
        self.vel[worlds] = np.stack([s.vel for s in starts])
        self.spin[worlds] = 0.0
        self.cursor_pos[worlds] = CURSOR_START
        self.cursor_vel[worlds] = 0.0
        self.held[worlds] = NOTHING_HELD
        self.damped[worlds] = False
        for m, setup in zip(worlds, setups):
            self.setups[m] = setup
            for k in range(N_PUCKS):
                self._forget_history(
                    self._bodies[m * N_PUCKS + k], self._shapes[m * N_PUCKS + k], float(self.masses[m, k])
                )
            self._elastic[m] = True
        self._all_elastic = bool(self._elastic.all())

    def _forget_history(self, body: pymunk.Body, shape: pymunk.Circle, mass: float) -> None:
        """Clear the per-body state Chipmunk keeps between steps, so a new episode never depends on the last.

        Chipmunk applies a body's overlap-correction bias velocity at the next step; a position
        update of zero length applies (and zeroes) it. Bodies and shapes stay in the Space, so
        the order Chipmunk finds contacts in, and with it exact agreement between a world in a
        batch and the same world alone, is kept. (Chipmunk also warm-starts a contact from the
        impulses of the same pair during the last 3 steps; that matters only if a reset world's
        pucks were touching when it ended and touch again within 3 steps of the new start.)
        """
        pymunk.Body.update_position(body, 0.0)
        body.mass = mass
        body.moment = pymunk.moment_for_circle(mass, 0, PUCK_RADIUS)
        shape.elasticity = _SHAPE_ELASTICITY

    def forget_contacts(self) -> None:
        """Clear Chipmunk's contact history in every world at once, so that the next step is a fresh Space's.

        Between steps Chipmunk keeps, per puck pair, the contact impulses of the last
        ``collision_persistence`` (3) steps, with which it warm-starts the pair's next contact, and per
        body the overlap-correction velocity of the last step; :meth:`reset_worlds` clears only the
        latter. A caller that restarts every world from unrelated states (the oracles, one test window
        per world) calls this after setting them. One Chipmunk step with every puck parked apart, at
        rest, and the persistence lowered to 1 drops every cached contact (none was touched in that step)
        and applies and zeroes the correction velocities; the Space then computes bit for bit what a new
        one of the same width would (same shapes, same order). The bodies' Space state is overwritten by
        the next :meth:`physics_step`; the numpy state arrays are not touched.
        """
        records = self._records
        records[:, _POS_COLS] = self._to_native((self._offset + _PARKED).reshape(-1, 2))
        records[:, _VEL_COLS] = 0.0
        records[:, _SPIN_COL] = 0.0
        pymunk.batch.set_space_bodies(self.space, _STATE_FIELDS, self._set_buffer)
        persistence = self.space.collision_persistence
        self.space.collision_persistence = 1
        self.space.step(DT)
        self.space.collision_persistence = persistence

    # -- one frame ----------------------------------------------------------------------

    def _update_elasticity(self, vel: np.ndarray) -> None:
        """Box2D's restitution threshold for puck contacts, without a per-contact Python callback.

        A pair in contact this step that approaches slower than 1 m/s must not bounce. Chipmunk
        multiplies the shapes' elasticities, so both pucks of such a pair get elasticity 0 for
        the step (a puck with a slow and a fast contact at once makes both inelastic: rare, and
        only for that step). Only shapes whose state changes are touched.
        """
        elastic = np.ones((self.n_worlds, N_PUCKS), dtype=np.bool_)
        if not _mark_slow_contacts(self.pos, vel, elastic) and self._all_elastic:
            return
        for m, k in zip(*np.nonzero(elastic != self._elastic)):
            self._shapes[m * N_PUCKS + k].elasticity = _SHAPE_ELASTICITY if elastic[m, k] else 0.0
        self._elastic = elastic
        self._all_elastic = bool(elastic.all())

    def _to_native(self, values: np.ndarray) -> np.ndarray:
        """Rows (flat puck index order) rearranged into pymunk's body iteration order."""
        return values if self._native_is_identity else values[self._native_order]

    def physics_step(self, contact_solve: bool = True) -> None:
        """One Box2D-ordered physics step of all worlds from their current state; the cursor does not move.

        From ``pos``, ``vel``, ``spin``, ``held`` and the setups: pair forces, damping (the held puck's stronger),
        wall contacts and the restitution threshold, then Chipmunk's puck contact solve and the move with wall
        impacts. Nothing is grabbed or dragged (:meth:`drag_held_pucks` is the drag). ``contact_solve=False``
        moves the pucks by ``x += dt v`` instead of stepping Chipmunk: the same step to rounding (about 1e-15 m)
        on a step where no two pucks touch and none touched in the last few steps (Chipmunk corrects overlaps on
        the next step and keeps contact impulses for 3 steps), which the caller must know; Chipmunk's bodies are
        not updated, and its next step places them afresh.
        """
        vel = self.vel + DT * pair_accelerations(self.pos, self.strengths, self.masses)
        holding = np.nonzero(self.held != NOTHING_HELD)[0]
        self.damped[holding, self.held[holding]] = True
        vel *= np.where(self.damped, _HELD_DAMPING_FACTOR, _FREE_DAMPING_FACTOR)[..., None]
        walls.resolve_discrete_contacts(self.pos, vel, self.spin)
        self._update_elasticity(vel)
        if not contact_solve:
            self.vel = vel
            self.pos = walls.advance_with_impacts(self.pos, self.vel, self.spin)
            return
        # Place bodies at x - dt*u so Chipmunk's position update lands them on x (module doc).
        records = self._records
        records[:, _POS_COLS] = self._to_native((self.pos + self._offset - DT * vel).reshape(-1, 2))
        records[:, _VEL_COLS] = self._to_native(vel.reshape(-1, 2))
        records[:, _SPIN_COL] = self._to_native(self.spin.reshape(-1))
        pymunk.batch.set_space_bodies(self.space, _STATE_FIELDS, self._set_buffer)
        self.space.step(DT)
        self._get_buffer.clear()
        pymunk.batch.get_space_bodies(self.space, _STATE_FIELDS, self._get_buffer)
        solved = np.frombuffer(self._get_buffer.float_buf(), dtype=np.float64).reshape(-1, _RECORD_SIZE)
        if not self._native_is_identity:
            solved = solved[self._native_rank]
        solved_pos = solved[:, _POS_COLS].reshape(self.n_worlds, N_PUCKS, 2) - self._offset
        self.vel = np.ascontiguousarray(solved[:, _VEL_COLS]).reshape(self.n_worlds, N_PUCKS, 2)
        self.spin = np.ascontiguousarray(solved[:, _SPIN_COL]).reshape(self.n_worlds, N_PUCKS)
        # Box2D's order: move, correct the overlaps of this step's contacts, then sweep for wall impacts.
        moved = solved_pos + DT * self.vel
        correct_puck_overlaps(self.pos, moved)
        self.pos = walls.advance_along(solved_pos, moved, self.vel, self.spin)

    def _click(self, clicking: np.ndarray) -> None:
        """Worlds in ``clicking`` (bool, M) let go of their puck, or grab the nearest puck within reach."""
        releasing = clicking & (self.held != NOTHING_HELD)
        grabbing = clicking & (self.held == NOTHING_HELD)
        self.held[releasing] = NOTHING_HELD
        if grabbing.any():
            dist = np.linalg.norm(self.pos[grabbing] - self.cursor_pos[grabbing, None, :], axis=-1)
            nearest = dist.argmin(axis=-1)
            within = dist[np.arange(len(nearest)), nearest] <= GRAB_RADIUS
            self.held[grabbing] = np.where(within, nearest, NOTHING_HELD)

    def drag_held_pucks(self) -> None:
        """The impulse 0.2 * (cursor - centre) / mass on each held puck, which a world gives right after a record."""
        holding = np.nonzero(self.held != NOTHING_HELD)[0]
        if len(holding) == 0:
            return
        puck = self.held[holding]
        pull = self.cursor_pos[holding] - self.pos[holding, puck]
        self.vel[holding, puck] += DRAG_IMPULSE_GAIN * pull / self.masses[holding, puck, None]

    def frame(self, out: np.ndarray | None = None) -> np.ndarray:
        """The current frames (M, 22) in the design's layout."""
        return pack_frames(self.cursor_pos, _HELD_ONE_HOT[self.held], self.pos, self.vel, out)

    def step_frame(self, actions: np.ndarray, first_of_action: bool, out: np.ndarray | None = None) -> np.ndarray:
        """Run one frame of ``actions`` (M,) in every world; returns the recorded frames (M, 22)."""
        self.physics_step()
        move_cursors(self.cursor_pos, self.cursor_vel, actions)
        if first_of_action:
            self._click(actions == Action.CLICK)
        frames = self.frame(out)
        self.drag_held_pucks()
        return frames

    def next_from_frames(self, frames: np.ndarray, keep_pucks: bool = False) -> np.ndarray:
        """The oracle's one-frame prediction: every world's next frame (M, 22) from a recorded frame (M, 22) each.

        Pucks, cursor and held puck are set from the frame (spin, which frames do not record, is taken as 0; with
        ``keep_pucks`` the pucks keep their simulated state, spin included, and only cursor and held come from the
        frame: an open-loop rollout; without it, no puck is taken to have been held before, which a frame does not
        record either), the drag impulse that followed the frame's record is applied, and one physics
        step runs; the cursor and held columns of the result are the input frame's (a caller with the data takes
        the next ones from there). The worlds' setups are those of the last :meth:`reset_worlds`.
        """
        if not keep_pucks:
            pucks = puck_view(np.asarray(frames, dtype=np.float64))
            self.pos = np.ascontiguousarray(pucks[..., POS])
            self.vel = np.ascontiguousarray(pucks[..., VEL])
            self.spin = np.zeros((self.n_worlds, N_PUCKS))
            self.damped = np.zeros((self.n_worlds, N_PUCKS), dtype=bool)  # a frame does not show who was held
        self.cursor_pos = np.ascontiguousarray(frames[:, CURSOR], dtype=np.float64)
        held = np.asarray(frames[:, HELD]) > 0.5
        self.held = np.where(held.any(axis=1), held.argmax(axis=1), NOTHING_HELD)
        self.drag_held_pucks()
        self.physics_step()
        return self.frame()

    def step_action(self, actions: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Run one action (5 frames) in every world; returns frames (M, 5, 22)."""
        actions = np.asarray(actions, dtype=np.int64)
        if out is None:
            out = np.empty((self.n_worlds, FRAMES_PER_ACTION, FRAME_SIZE))
        for f in range(FRAMES_PER_ACTION):
            self.step_frame(actions, f == 0, out[:, f])
        return out

    def run_opening(self, out: np.ndarray | None = None) -> np.ndarray:
        """The 5 opening frames with the cursor resting and nothing held: (M, 5, 22)."""
        return self.step_action(np.full(self.n_worlds, Action.NONE), out)
