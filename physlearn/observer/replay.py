"""Replaying observed frames under many hypotheses at once: the observer's batched likelihood simulator.

:class:`HypothesisWorlds` is the project's :class:`~physlearn.world.simulator.BatchedWorlds` with one
world per hypothesis (setup) and two extra moves:

* :meth:`HypothesisWorlds.restart` puts every world in the state an observed frame shows: puck positions
  and velocities, the cursor and the held puck, then gives the held puck the drag impulse the world gives
  it right after recording a frame (0.2 x (cursor - centre) / mass: from observed quantities only, but
  divided by each hypothesis's own mass).
* :meth:`HypothesisWorlds.follow` advances every world one frame with the cursor position and held puck
  taken from the next observed frame instead of from actions (a frame holds the cursor's position but
  not its velocity, and the grab rule would pick a puck from the simulated positions; the observed held
  flag is what happened).

One physics step is the simulator's own (forces, damping, walls, the contact solve), so under the true setup a
replay from an observed frame gives the world's own next frames. On frames where no pair of pucks in any world
can touch (:func:`_contact_possible`, with a margin of two steps' closing speed), and for a few frames after, the
replay steps without the puck-pair contacts (``physics_step(contact_solve=False)``): bit for bit the same step
when no pair touches (a pair's warm-start impulses only carry over between steps in which it touches), and a
little cheaper. (With Chipmunk, until wave 7, the pair solve was most of a frame's cost, and the aftermath covered
its overlap correction and cached impulses.) Spin is not in the frames, and it matters: wall friction (0.98) turns
spin into a large tangential kick at the next bounce. Each world keeps the spin its own replay gave it, so under
the true setup it stays the world's own; only the first frame needs a guess (:func:`initial_spin`). The per-frame
order is the simulator's: physics step, cursor, held, record, drag.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from physlearn.observer.hypotheses import HypothesisSpace
from physlearn.world import walls
from physlearn.world.constants import (
    CENTRE_X_MAX,
    CENTRE_X_MIN,
    CENTRE_Y_MAX,
    CENTRE_Y_MIN,
    DT,
    LINEAR_SLOP,
    N_PUCKS,
    POLYGON_SKIN,
    PUCK_RADIUS,
)
from physlearn.world.layout import CURSOR, HELD, POS, VEL, puck_view
from physlearn.world.simulator import NOTHING_HELD, BatchedWorlds
from physlearn.world.start_states import StartState

#: Frames the pair contacts keep being solved after the last frame a contact was possible (a margin: the solve
#: keeps nothing from a step in which a pair does not touch).
CONTACT_AFTERMATH = 4
#: Margin, in steps of the pair's closing speed, within which a contact counts as possible.
CONTACT_MARGIN_STEPS = 2.0


@njit(cache=True)
def _contact_possible(pos, vel) -> bool:
    """Whether any two pucks of any world (pos, vel: (M, 4, 2)) may touch within CONTACT_MARGIN_STEPS steps."""
    reach = 2 * PUCK_RADIUS + LINEAR_SLOP
    for m in range(pos.shape[0]):
        for i in range(N_PUCKS):
            for j in range(i + 1, N_PUCKS):
                dx = pos[m, j, 0] - pos[m, i, 0]
                dy = pos[m, j, 1] - pos[m, i, 1]
                closing = math.hypot(vel[m, j, 0] - vel[m, i, 0], vel[m, j, 1] - vel[m, i, 1])
                if math.hypot(dx, dy) <= reach + CONTACT_MARGIN_STEPS * DT * closing:
                    return True
    return False


def initial_spin(frame: np.ndarray) -> np.ndarray:
    """Spins (4,) to start a replay from a trial's first frame.

    A trial starts with every puck at rest in spin, so a puck can only spin at its first frame if it
    bounced off a wall in the step that made the frame: it is then within one step's travel (plus the
    walls' skin) of a face and moving away from it. Wall friction almost always sticks in a bounce (it
    slips only when the tangential slip exceeds about 5.7 times the approach speed), so such a puck rolls
    along the face: its contact point does not slip, which fixes its spin from its tangential velocity.
    Every other puck starts without spin (a puck-puck contact's friction, 0.05, spins it far less).
    """
    pucks = puck_view(frame)
    pos, vel = pucks[:, POS], pucks[:, VEL]
    spin = np.zeros(N_PUCKS)
    for axis, (low, high) in enumerate(((CENTRE_X_MIN, CENTRE_X_MAX), (CENTRE_Y_MIN, CENTRE_Y_MAX))):
        tangent = 1 - axis
        for normal, gap in ((1.0, pos[:, axis] - low), (-1.0, high - pos[:, axis])):
            bounced = (gap <= POLYGON_SKIN + np.abs(vel[:, axis]) * DT) & (vel[:, axis] * normal >= 0.0)
            rolling = walls.rolling_spin(vel[:, tangent], axis, normal)
            spin = np.where(bounced, rolling, spin)
    return spin


def held_index(frame: np.ndarray) -> int:
    """The held puck (0-3) of one frame (22,), or ``NOTHING_HELD``."""
    flags = frame[HELD]
    return int(flags.argmax()) if flags.max() > 0.5 else NOTHING_HELD


class HypothesisWorlds(BatchedWorlds):
    """One world per hypothesis, driven by an observed trial rather than by actions."""

    def __init__(self, space: HypothesisSpace, skip_free_contact_solve: bool = True):
        super().__init__(len(space))
        #: Leave the pair contacts out on frames where no contact is possible (module doc); False: always solve them.
        self.skip_free_contact_solve = skip_free_contact_solve
        self._pair_frames_left = 0
        # Any valid state will do until the first restart: the simulator's parked pucks, at rest.
        parked = StartState(self.pos[0].copy(), np.zeros_like(self.pos[0]))
        self.reset_worlds(np.arange(len(space)), list(space.setups), [parked] * len(space))

    def restart(self, frame: np.ndarray, first: bool = False) -> None:
        """Every world takes the state of observed ``frame`` (22,), then the held puck's drag impulse.

        ``first``: the trial's first frame, whose spins are guessed (:func:`initial_spin`) and where no puck has been
        held yet; otherwise each world keeps its own spins and the damping of the pucks held so far.
        """
        pucks = puck_view(frame)
        if first:
            self.spin[:] = initial_spin(frame)
            self.damped[:] = False  # a new trial: no puck has been held yet
        self.pos[:] = pucks[:, POS]
        self.vel[:] = pucks[:, VEL]
        if first:
            self.begin_contacts_at_first_frame()
        self.cursor_pos[:] = frame[CURSOR]
        self.held[:] = held_index(frame)
        self.drag_held_pucks()

    def _replay_step(self) -> None:
        """The simulator's physics step, without the pair contacts where no contact is possible."""
        if _contact_possible(self.pos, self.vel) or not self.skip_free_contact_solve:
            self._pair_frames_left = CONTACT_AFTERMATH
        contact_solve = self._pair_frames_left > 0
        if contact_solve:
            self._pair_frames_left -= 1
        self.physics_step(contact_solve=contact_solve)

    def follow(self, frame: np.ndarray) -> np.ndarray:
        """One frame under every hypothesis, with ``frame``'s cursor and held puck; returns positions (H, 4, 2).

        The returned array is the worlds' own position array (valid until the next step).
        """
        self._replay_step()
        self.cursor_pos[:] = frame[CURSOR]
        self.held[:] = held_index(frame)
        positions = self.pos
        self.drag_held_pucks()
        return positions
