"""The batched simulator: M pucks worlds side by side in one pymunk Space.

One frame of all worlds costs one Chipmunk step plus a few dozen numpy operations, whatever M
is. pymunk resolves only puck-puck contacts; forces, damping, the cursor, dragging and the walls
are computed in numpy over all worlds at once (see :mod:`physlearn.world.walls`).

Box2D and Chipmunk order a step differently. Box2D: ``v += dt F/m``; damping; solve contacts
at the current positions; ``x += dt v``. Chipmunk: ``x += dt v``; find contacts there; solve.
To get Box2D's order from Chipmunk, each frame the bodies are placed at ``x - dt u`` with
velocity ``u`` (forces and damping already applied), so Chipmunk's own position update lands
them on ``x`` where it finds and solves the contacts; numpy then performs ``x += dt v`` with the
solved velocity, bouncing off the walls at the moment of impact.

Per frame: physics step; move the cursor; click handling (first frame of an action); record the
frame; the drag impulse on the held puck. (DESIGN section 1 lists the record before the click;
the reference trajectories show the cursor already moved and a grabbed puck already held in the
frame of the action, so the cursor move and the click come before the record.)
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import pymunk
import pymunk.batch

from physlearn.world import walls
from physlearn.world.constants import (
    ARENA_WIDTH,
    CURSOR_START,
    DRAG_IMPULSE_GAIN,
    DT,
    FRAMES_PER_ACTION,
    FREE_DAMPING,
    GRAB_RADIUS,
    HELD_DAMPING,
    LINEAR_SLOP,
    N_PUCKS,
    OPENING_FRAMES,
    PUCK_PUCK_FRICTION,
    PUCK_PUCK_RESTITUTION,
    PUCK_RADIUS,
    RESTITUTION_VELOCITY_THRESHOLD,
)
from physlearn.world.cursor import Action, move_cursors
from physlearn.world.layout import FRAME_SIZE, pack_frames
from physlearn.world.setups import WorldSetup, setup_batch_arrays
from physlearn.world.start_states import StartState

#: Worlds sit this far apart along x so that pucks of different worlds never meet.
WORLD_SPACING = ARENA_WIDTH + 4.0
NOTHING_HELD = -1
#: Fraction of a puck overlap Chipmunk leaves uncorrected after one second.
PUCK_OVERLAP_BIAS = (1.0 - 0.2) ** 60
_PUCK_COLLISION_TYPE = 1
_STATE_FIELDS = pymunk.batch.BodyFields.POSITION | pymunk.batch.BodyFields.VELOCITY | pymunk.batch.BodyFields.ANGULAR_VELOCITY
_LAYOUT = pymunk.batch.get_body_layout(_STATE_FIELDS)
_POS_COLS = slice(_LAYOUT[pymunk.batch.BodyFields.POSITION][0], _LAYOUT[pymunk.batch.BodyFields.POSITION][0] + 2)
_VEL_COLS = slice(_LAYOUT[pymunk.batch.BodyFields.VELOCITY][0], _LAYOUT[pymunk.batch.BodyFields.VELOCITY][0] + 2)
_SPIN_COL = _LAYOUT[pymunk.batch.BodyFields.ANGULAR_VELOCITY][0]


def _inelastic_when_slow(arbiter: pymunk.Arbiter, space: pymunk.Space, data) -> None:
    """Box2D's restitution threshold: contacts approaching slower than 1 m/s do not bounce."""
    body_a, body_b = arbiter.bodies
    approach = -(body_b.velocity - body_a.velocity).dot(arbiter.normal)
    arbiter.restitution = PUCK_PUCK_RESTITUTION if approach > RESTITUTION_VELOCITY_THRESHOLD else 0.0
    arbiter.friction = PUCK_PUCK_FRICTION


class BatchedWorlds:
    """M independent pucks worlds stepped together.

    State lives in numpy arrays: ``pos``/``vel`` (M, 4, 2), ``spin`` (M, 4), ``cursor_pos``/
    ``cursor_vel`` (M, 2), ``held`` (M,) puck index or ``NOTHING_HELD``. The pymunk Space
    mirrors positions and velocities only for the contact solve.
    """

    def __init__(self, n_worlds: int):
        if n_worlds < 1:
            raise ValueError("n_worlds must be at least 1")
        self.n_worlds = n_worlds
        self.pos = np.zeros((n_worlds, N_PUCKS, 2))
        self.vel = np.zeros((n_worlds, N_PUCKS, 2))
        self.spin = np.zeros((n_worlds, N_PUCKS))
        self.cursor_pos = np.tile(CURSOR_START, (n_worlds, 1)).astype(float)
        self.cursor_vel = np.zeros((n_worlds, 2))
        self.held = np.full(n_worlds, NOTHING_HELD)
        self.masses = np.ones((n_worlds, N_PUCKS))
        self.strengths = np.zeros((n_worlds, N_PUCKS, N_PUCKS))
        self.setups: list[WorldSetup | None] = [None] * n_worlds
        self._offset = np.zeros((n_worlds, 1, 2))
        self._offset[:, 0, 0] = np.arange(n_worlds) * WORLD_SPACING
        self._build_space()

    # -- construction -------------------------------------------------------------------

    def _build_space(self) -> None:
        space = pymunk.Space()
        space.damping = 1.0
        space.collision_slop = LINEAR_SLOP
        space.collision_bias = PUCK_OVERLAP_BIAS
        space.on_collision(_PUCK_COLLISION_TYPE, _PUCK_COLLISION_TYPE, pre_solve=_inelastic_when_slow)
        self._bodies: list[pymunk.Body] = []
        self._shapes: list[pymunk.Circle] = []
        for m in range(self.n_worlds):
            for k in range(N_PUCKS):
                body = pymunk.Body(1.0, pymunk.moment_for_circle(1.0, 0, PUCK_RADIUS))
                body.position = (m * WORLD_SPACING + 1.0 + k, 1.0)
                shape = pymunk.Circle(body, PUCK_RADIUS)
                shape.collision_type = _PUCK_COLLISION_TYPE
                shape.friction = np.sqrt(PUCK_PUCK_FRICTION)
                space.add(body, shape)
                self._bodies.append(body)
                self._shapes.append(shape)
        self.space = space
        ids = pymunk.batch.Buffer()
        pymunk.batch.get_space_bodies(space, pymunk.batch.BodyFields.BODY_ID, ids)
        native_ids = np.frombuffer(ids.int_buf(), dtype=np.uintp)
        index_of_id = {body.id: k for k, body in enumerate(self._bodies)}
        #: native_order[r] = flat puck index (world * 4 + puck) of the r-th record pymunk iterates.
        self._native_order = np.array([index_of_id[int(i)] for i in native_ids])
        self._records = np.zeros((len(self._bodies), _LAYOUT.float_stride))
        self._set_buffer = pymunk.batch.Buffer()
        self._set_buffer.set_float_buf(self._records)
        self._get_buffer = pymunk.batch.Buffer()

    # -- resetting ----------------------------------------------------------------------

    def reset_worlds(self, worlds: Sequence[int] | np.ndarray, setups: Sequence[WorldSetup], starts: Sequence[StartState]) -> None:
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
        for m, setup in zip(worlds, setups):
            self.setups[m] = setup
            for k in range(N_PUCKS):
                body = self._bodies[m * N_PUCKS + k]
                body.mass = float(self.masses[m, k])
                body.moment = pymunk.moment_for_circle(body.mass, 0, PUCK_RADIUS)

    # -- one frame ----------------------------------------------------------------------

    def _accelerations(self) -> np.ndarray:
        """Pairwise force accelerations (M, 4, 2): a_i = sum_j G_ij M_j (p_j - p_i) / r^3."""
        delta = self.pos[:, None, :, :] - self.pos[:, :, None, :]
        dist_sq = np.einsum("mijc,mijc->mij", delta, delta)
        idx = np.arange(N_PUCKS)
        dist_sq[:, idx, idx] = 1.0
        scale = self.strengths * self.masses[:, None, :] / (dist_sq * np.sqrt(dist_sq))
        return np.einsum("mij,mijc->mic", scale, delta)

    def _physics_step(self) -> None:
        """One Box2D-ordered physics step of all worlds."""
        vel = self.vel + DT * self._accelerations()
        damping = np.full((self.n_worlds, N_PUCKS), 1.0 - DT * FREE_DAMPING)
        holding = np.nonzero(self.held != NOTHING_HELD)[0]
        damping[holding, self.held[holding]] = max(0.0, 1.0 - DT * HELD_DAMPING)
        vel *= damping[..., None]
        walls.resolve_discrete_contacts(self.pos, vel, self.spin)
        # Place bodies at x - dt*u so Chipmunk's position update lands them on x (see module doc).
        records = self._records
        flat = self._native_order
        records[:, _POS_COLS] = (self.pos + self._offset - DT * vel).reshape(-1, 2)[flat]
        records[:, _VEL_COLS] = vel.reshape(-1, 2)[flat]
        records[:, _SPIN_COL] = self.spin.reshape(-1)[flat]
        pymunk.batch.set_space_bodies(self.space, _STATE_FIELDS, self._set_buffer)
        self.space.step(DT)
        self._get_buffer.clear()
        pymunk.batch.get_space_bodies(self.space, _STATE_FIELDS, self._get_buffer)
        solved = np.frombuffer(self._get_buffer.float_buf(), dtype=np.float64).reshape(-1, _LAYOUT.float_stride)
        unordered = np.empty_like(solved)
        unordered[flat] = solved
        solved_pos = unordered[:, _POS_COLS].reshape(self.n_worlds, N_PUCKS, 2) - self._offset
        self.vel = np.ascontiguousarray(unordered[:, _VEL_COLS]).reshape(self.n_worlds, N_PUCKS, 2)
        self.spin = np.ascontiguousarray(unordered[:, _SPIN_COL]).reshape(self.n_worlds, N_PUCKS)
        self.pos = walls.advance_with_impacts(solved_pos, self.vel, self.spin)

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

    def _drag(self) -> None:
        """The impulse 0.2 * (cursor - centre) on each held puck."""
        holding = np.nonzero(self.held != NOTHING_HELD)[0]
        if len(holding) == 0:
            return
        puck = self.held[holding]
        pull = self.cursor_pos[holding] - self.pos[holding, puck]
        self.vel[holding, puck] += DRAG_IMPULSE_GAIN * pull / self.masses[holding, puck, None]

    def frame(self, out: np.ndarray | None = None) -> np.ndarray:
        """The current frames (M, 22) in the design's layout."""
        held = np.zeros((self.n_worlds, N_PUCKS))
        holding = np.nonzero(self.held != NOTHING_HELD)[0]
        held[holding, self.held[holding]] = 1.0
        return pack_frames(self.cursor_pos, held, self.pos, self.vel, out)

    def step_frame(self, actions: np.ndarray, first_of_action: bool, out: np.ndarray | None = None) -> np.ndarray:
        """Run one frame of ``actions`` (M,) in every world; returns the recorded frames (M, 22)."""
        self._physics_step()
        move_cursors(self.cursor_pos, self.cursor_vel, actions)
        if first_of_action:
            self._click(actions == Action.CLICK)
        frames = self.frame(out)
        self._drag()
        return frames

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
