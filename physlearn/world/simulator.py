"""The batched simulator: M pucks worlds stepped together, as the reference's Box2D steps one.

State lives in numpy arrays over all worlds; one frame of all worlds is a few numpy operations and compiled
loops (numba), whatever M is: forces (:mod:`physlearn.world.forces`), damping, the contact solve and move
(:mod:`physlearn.world.contacts`: Box2D 2.1's island order, warm starting, 3 velocity and 3 position
iterations), the sweep for wall impacts (:mod:`physlearn.world.walls`), the cursor and dragging. Each world is
computed on its own, so **a world in a batch gives bit for bit the frames it gives alone**, whatever the batch.

Box2D's order within a step: ``v += dt F/m``; damping; solve the contacts found at the current positions;
``x += dt v``; position correction; time of impact against the walls.

A puck once held keeps the held puck's damping after it is let go (``damped``): the reference sets a grabbed
body's damping to 10 and never sets it back (control_world.js compares a frame index with an undefined length),
and its trajectories show released pucks slowing by 1 - 10/60 per step.

Per frame: physics step; move the cursor; click handling (first frame of an action); record the
frame; the drag impulse on the held puck (docs/world.md, "Order within a frame": the reference
trajectories show the cursor already moved and a grabbed puck already held in the
frame of the action, so the cursor move and the click come before the record.)

(Until wave 7 the puck contacts were Chipmunk's, through pymunk, in one Space holding every world; its overlap
correction, contact points and solver order departed from Box2D's, and it made the batch exact only up to the
order its spatial index found contacts in.)
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from physlearn.world.constants import (
    CURSOR_START,
    DRAG_IMPULSE_GAIN,
    DT,
    FRAMES_PER_ACTION,
    FREE_DAMPING,
    GRAB_RADIUS,
    HELD_DAMPING,
    N_PUCKS,
)
from physlearn.world.contacts import ContactState, solve_contacts
from physlearn.world.cursor import Action, move_cursors
from physlearn.world.forces import pair_accelerations
from physlearn.world.layout import CURSOR, FRAME_SIZE, HELD, NOTHING_HELD, POS, VEL, pack_frames, puck_view
from physlearn.world.setups import WorldSetup, setup_batch_arrays
from physlearn.world.start_states import StartState

#: The most worlds one simulator holds (a bound on what a caller may ask for, e.g. the specs of one replay).
MAX_WORLDS = 128 * 128
_PARKED = np.array([[1.5, 1.2], [4.5, 1.2], [1.5, 2.8], [4.5, 2.8]])
#: Box2D's linear damping per step: v *= max(0, 1 - dt c).
_FREE_DAMPING_FACTOR = max(0.0, 1.0 - DT * FREE_DAMPING)
_HELD_DAMPING_FACTOR = max(0.0, 1.0 - DT * HELD_DAMPING)
#: Row k is the held flags while puck k is held; the last row (index NOTHING_HELD) is all zero.
_HELD_ONE_HOT = np.vstack([np.eye(N_PUCKS), np.zeros(N_PUCKS)])


class BatchedWorlds:
    """M independent pucks worlds stepped together.

    State lives in numpy arrays: ``pos``/``vel`` (M, 4, 2), ``spin`` (M, 4), ``cursor_pos``/
    ``cursor_vel`` (M, 2), ``held`` (M,) puck index or ``NOTHING_HELD``, ``damped`` (M, 4), and the contact
    history Box2D warm-starts from (the impulses each contact ended the last step with).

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
        #: What the worlds' contacts keep between steps (warm-start impulses, contact order, broad phase).
        self._contacts = ContactState(n_worlds)

    # -- resetting ----------------------------------------------------------------------

    def reset_worlds(
        self, worlds: Sequence[int] | np.ndarray, setups: Sequence[WorldSetup], starts: Sequence[StartState]
    ) -> None:
        """Give ``worlds`` new setups and start states; cursor at rest at its start, nothing held, no contacts."""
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
        self._contacts.forget(worlds)
        for m, setup in zip(worlds, setups):
            self.setups[m] = setup

    def forget_contacts(self) -> None:
        """Clear every world's contact history (the impulses Box2D warm-starts a contact with), so that the next
        step is a fresh simulator's.

        A caller that restarts every world from unrelated states (the oracles, one test window per world) calls
        this after setting them; :meth:`reset_worlds` does it for the worlds it resets.
        """
        self._contacts.forget()

    def begin_contacts_at_first_frame(self) -> None:
        """Every world's contact history as a world has it at its first recorded frame: made one step earlier, at
        ``pos - dt vel``, and stepped to ``pos`` in free flight (the broad phase's fat boxes and contact order
        depend on that step). For a replay that starts from a trial's first frame.
        """
        self._contacts.begin_after_one_step(self.pos - DT * self.vel, self.pos)

    # -- one frame ----------------------------------------------------------------------

    def physics_step(self, contact_solve: bool = True) -> None:
        """One Box2D step of all worlds from their current state; the cursor does not move.

        From ``pos``, ``vel``, ``spin``, ``held`` and the setups: pair forces, damping (the held puck's, and a once
        held puck's, stronger), the contact solve with the walls and between pucks, the move and its position
        correction, then the sweep for wall impacts. Nothing is grabbed or dragged (:meth:`drag_held_pucks` is
        the drag). ``contact_solve=False`` leaves the contacts between pucks out: the same step bit for bit on a
        step where no two pucks touch, which the caller must know.
        """
        vel = self.vel + DT * pair_accelerations(self.pos, self.strengths, self.masses)
        holding = np.nonzero(self.held != NOTHING_HELD)[0]
        self.damped[holding, self.held[holding]] = True
        vel *= np.where(self.damped, _HELD_DAMPING_FACTOR, _FREE_DAMPING_FACTOR)[..., None]
        self.spin = np.ascontiguousarray(self.spin)
        end = solve_contacts(self.pos, vel, self.spin, 1.0 / self.masses, self._contacts, contact_solve)
        self.vel = vel
        self.pos = end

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
