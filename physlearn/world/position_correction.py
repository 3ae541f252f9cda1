"""Box2D's position correction of puck contacts, over all worlds at once.

After Box2D moves the bodies of a step it pushes apart the pucks of every contact it solved in that step (those
found touching at the step's start) that still overlap by more than the linear slop: up to
``POSITION_ITERATIONS`` passes, each moving the pair apart by ``BAUMGARTE`` of the excess overlap (at most
``MAX_LINEAR_CORRECTION``), split evenly between the two pucks whatever their masses (Box2D 2.1's "equalized"
masses), and stopping after the first pass that found no overlap deeper than 1.5 slops. Pucks that bounced apart
within the step are no longer overlapping and are not moved. Chipmunk's own correction (a bias velocity computed
before the move from the overlap at the step's start, applied at the next step) is switched off
(:mod:`physlearn.world.simulator`); it pushed every colliding pair apart by a fifth of its overlap at detection,
which the reference never does, and cost a third of the agreement with it on passive trials.

The kernel is compiled with numba; each world is corrected on its own, so a world's result never depends on its
batch.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from physlearn.world.constants import LINEAR_SLOP, N_PUCKS, PUCK_RADIUS

#: Box2D's b2_contactBaumgarte, b2_maxLinearCorrection and the positionIterations control_world.js passes to
#: b2World.Step.
BAUMGARTE = 0.2
MAX_LINEAR_CORRECTION = 0.2
POSITION_ITERATIONS = 3
#: A pass that finds no contact deeper than this ends the correction (b2ContactSolver.SolvePositionConstraints).
_DONE_SEPARATION = -1.5 * LINEAR_SLOP
_CONTACT_DISTANCE = 2 * PUCK_RADIUS


@njit(cache=True)
def _correct(start, pos):
    for m in range(pos.shape[0]):
        for _ in range(POSITION_ITERATIONS):
            deepest = 0.0
            for i in range(N_PUCKS):
                for j in range(i + 1, N_PUCKS):
                    sx = start[m, j, 0] - start[m, i, 0]
                    sy = start[m, j, 1] - start[m, i, 1]
                    if sx * sx + sy * sy > _CONTACT_DISTANCE * _CONTACT_DISTANCE:
                        continue  # not a contact of this step
                    dx = pos[m, j, 0] - pos[m, i, 0]
                    dy = pos[m, j, 1] - pos[m, i, 1]
                    d = math.sqrt(dx * dx + dy * dy)
                    if d == 0.0:
                        nx, ny = 1.0, 0.0
                    else:
                        nx, ny = dx / d, dy / d
                    separation = d - _CONTACT_DISTANCE
                    deepest = min(deepest, separation)
                    c = min(max(BAUMGARTE * (separation + LINEAR_SLOP), -MAX_LINEAR_CORRECTION), 0.0)
                    push = -0.5 * c
                    pos[m, i, 0] -= push * nx
                    pos[m, i, 1] -= push * ny
                    pos[m, j, 0] += push * nx
                    pos[m, j, 1] += push * ny
            if deepest > _DONE_SEPARATION:
                break


def correct_puck_overlaps(start: np.ndarray, pos: np.ndarray) -> None:
    """Push apart, in place, the pucks of ``pos`` (M, 4, 2) that touched at ``start`` (M, 4, 2) and still overlap."""
    _correct(start, pos)
