"""The world's free step for every setup at once, setups last: the segment observer's rollouts.

:meth:`physlearn.models.relational.RelationalPredictor.free_step` steps a batch of windows (B, 5, 22) with the
batch first, as training needs. The segment observer rolls one seen state on under all 3,645 setups, and in that
layout most of a step goes to batched 12 x 4 gathers and to sums over short axes. Here the state is kept as
(4 pucks, 2, H setups), so each operation runs along the setups: the same step, ``v' = (v + K(x))(1 - dt c)``,
``x' = x + dt v'``, with ``K`` summed over the six unordered pairs (each pair's ``d / r^3`` computed once and
given to both pucks with their own coefficients). It agrees with ``free_step`` to float32 rounding
(``tests/inference/test_rollout.py``) and is about 10 times faster at 3,645 setups than ``free_step`` on windows
(``physlearn bench segments``: 0.41 ms a step against 4.1 ms on one thread of this machine).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from numba import njit

from physlearn.models.relational import EDGES, MIN_DISTANCE, PAIR_OF_EDGE, damping_factors
from physlearn.models.world_latent import pair_coefficients
from physlearn.world.constants import DT, N_PUCKS
from physlearn.world.layout import POS, VEL
from physlearn.world.setups import PAIRS

_FIRST = [i for i, _ in PAIRS]
_SECOND = [j for _, j in PAIRS]


@dataclass(frozen=True)
class Pull:
    """The cursor's pull on held pucks over a segment's steps: ``pulled`` (k, 4) bool, the pucks pulled before each
    step, toward ``cursor`` (k, 2) float32 by ``gain (cursor - x) / mass``, the masses ``body_masses`` (4, H)
    float32 (each setup's)."""

    pulled: np.ndarray
    cursor: np.ndarray
    body_masses: np.ndarray
    gain: float


class SetupRollout:
    """The free step under each of ``latents`` (H, 10), the state (4, 2, H) positions and velocities."""

    def __init__(self, latents: torch.Tensor):
        coefficients = pair_coefficients(latents, EDGES, PAIR_OF_EDGE)  # (H, 12): k_ij per ordered edge
        #: (4, 6, H): pair p's effect on each puck per unit of d/r^3 (d from its first puck to its second):
        #: +k_ij on the first, -k_ji on the second, 0 on the others.
        signed = torch.zeros(N_PUCKS, len(PAIRS), len(latents), dtype=coefficients.dtype)
        for p, (i, j) in enumerate(PAIRS):
            signed[i, p] = coefficients[:, EDGES.index((i, j))]
            signed[j, p] = -coefficients[:, EDGES.index((j, i))]
        self.signed = signed[:, :, None]  # (4, 6, 1, H), broadcast over the two axes
        self.setups = len(latents)

    def start(self, pucks: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """One seen state (4, 4: x, y, vx, vy per puck) as every setup's (4, 2, H) positions and velocities."""
        pos = pucks[:, :2, None].expand(-1, -1, self.setups).contiguous()
        vel = pucks[:, 2:, None].expand(-1, -1, self.setups).contiguous()
        return pos, vel

    def step(self, pos: torch.Tensor, vel: torch.Tensor, damped: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """One free step of every setup; ``damped`` (4,) bool: the pucks with the held damping this step (held now or
        before, :meth:`~physlearn.inference.history.FrameHistory.damped`), as ``free_step`` takes them."""
        rel = pos[_SECOND] - pos[_FIRST]  # (6, 2, H)
        dist = (rel * rel).sum(dim=1).sqrt().clamp(min=MIN_DISTANCE)  # (6, H)
        per_pair = rel * dist.pow(-3)[:, None]
        change = (self.signed * per_pair[None]).sum(dim=1)  # (4, 2, H)
        vel = (vel + change) * damping_factors(damped, vel.dtype)[..., None]
        return pos + DT * vel, vel

    def roll_segment(self, seen: np.ndarray, damped: np.ndarray, moved: np.ndarray, pull: Pull | None = None):
        """Every setup's positions (k, 4, 2, H) float32 over a segment's ``k`` steps from the seen state ``seen[0]``.

        ``seen`` (k + 1, 4, 4) float32: the seen pucks; ``damped`` (k, 4) bool: each step's held damping (as
        :meth:`step` takes it); ``moved`` (k, 4) bool: the pucks set to the seen state after each step (driven or
        held: their state is the frame's); ``pull``: the cursor's pull on held pucks before each step. The same
        float32 arithmetic as :meth:`step` with those edits between steps, part in compiled loops (below), so the
        same positions to the bit as :meth:`roll_segment_stepwise` (tests/inference/test_rollout.py) in less time:
        its per-step tensor calls and gathers were most of a judge's reading (``physlearn bench segments``)."""
        k, setups, pairs = len(damped), self.setups, len(PAIRS)
        seen = np.ascontiguousarray(seen, dtype=np.float32)
        pos = np.ascontiguousarray(np.broadcast_to(seen[0, :, :2, None], (N_PUCKS, 2, setups)))
        vel = np.ascontiguousarray(np.broadcast_to(seen[0, :, 2:, None], (N_PUCKS, 2, setups)))
        rel, per_pair, change = (_floats(n, 2, setups) for n in (pairs, pairs, N_PUCKS))
        squared, dist, inv_cube = (_floats(pairs, setups) for _ in range(3))
        terms = _floats(N_PUCKS, pairs, 2, setups)
        factors = damping_factors(torch.from_numpy(np.asarray(damped)), torch.float32)[..., 0].numpy()  # (k, 4)
        predicted = np.empty((k, N_PUCKS, 2, setups), dtype=np.float32)
        rel_array, squared_array, change_array = rel.numpy(), squared.numpy(), change.numpy()  # views, made once
        inv_cube_rows, per_pair_rows = inv_cube[:, None], per_pair[None]  # step's broadcasts, made once
        for step in range(k):
            if pull is not None and pull.pulled[step].any():
                _pull(pos, vel, pull.pulled[step], pull.cursor[step], pull.body_masses, np.float32(pull.gain))
            _pair_offsets(pos, _FIRST_INDEX, _SECOND_INDEX, rel_array, squared_array)
            torch.sqrt(squared, out=dist)
            torch.clamp(dist, min=MIN_DISTANCE, out=dist)
            torch.pow(dist, -3, out=inv_cube)
            torch.mul(rel, inv_cube_rows, out=per_pair)
            torch.mul(self.signed, per_pair_rows, out=terms)
            torch.sum(terms, dim=1, out=change)
            _advance(pos, vel, change_array, factors[step], moved[step], seen[step + 1], _DT32, predicted[step])
        return predicted

    def roll_segment_stepwise(self, seen: np.ndarray, damped: np.ndarray, moved: np.ndarray, pull: Pull | None = None):
        """:meth:`roll_segment` by :meth:`step` and tensor edits, one step at a time: the reference it is checked
        and timed against (the segment observer's rollout until wave 16)."""
        seen_t = torch.from_numpy(np.ascontiguousarray(seen, dtype=np.float32))
        pos, vel = self.start(seen_t[0])
        damped_t = torch.from_numpy(np.asarray(damped))
        predicted = torch.empty(len(damped), N_PUCKS, 2, self.setups, dtype=torch.float32)
        for step in range(len(damped)):
            if pull is not None:
                pulled = np.flatnonzero(pull.pulled[step])
                if len(pulled):
                    cursor = torch.from_numpy(pull.cursor[step])
                    body_masses = torch.from_numpy(pull.body_masses)
                    vel[pulled] += pull.gain * (cursor[None, :, None] - pos[pulled]) / body_masses[pulled, None]
            pos, vel = self.step(pos, vel, damped_t[step])
            moved_now = np.flatnonzero(moved[step])
            if len(moved_now):
                pos[moved_now] = seen_t[step + 1, moved_now][:, POS, None]
                vel[moved_now] = seen_t[step + 1, moved_now][:, VEL, None]
            predicted[step] = pos
        return predicted.numpy()


# The segment's rollout (SetupRollout.roll_segment): step's operations in the same order on the same values. The
# exactly rounded ones (differences, products, the damping and the position update, the cursor's pull) run in
# compiled loops; those whose rounding is torch's own (its vectorised sqrt and pow, and the sum over the six pairs,
# whose order differs in the last columns) stay torch's, on tensors of step's layouts, so the positions are the
# same to the bit (tests/inference/test_rollout.py).
_FIRST_INDEX = np.array(_FIRST, dtype=np.int64)
_SECOND_INDEX = np.array(_SECOND, dtype=np.int64)
_DT32 = np.float32(DT)


def _floats(*shape: int) -> torch.Tensor:
    """A float32 buffer of ``shape`` (contiguous: the layout of step's own tensors)."""
    return torch.empty(*shape, dtype=torch.float32)


@njit(cache=True)
def _pair_offsets(pos, first, second, rel, squared):
    """``rel`` (6, 2, H): each pair's second puck's position less its first's; ``squared`` (6, H): its length
    squared (a sum of two terms: any order gives step's)."""
    for p in range(len(first)):
        i, j = first[p], second[p]
        for h in range(pos.shape[2]):
            dx = pos[j, 0, h] - pos[i, 0, h]
            dy = pos[j, 1, h] - pos[i, 1, h]
            rel[p, 0, h] = dx
            rel[p, 1, h] = dy
            squared[p, h] = dx * dx + dy * dy


@njit(cache=True)
def _advance(pos, vel, change, factors, moved, seen, dt, out):
    """The rest of one step in place: ``v' = (v + change) factor``, ``x' = x + dt v'`` (4, 2, H), then the ``moved``
    pucks (4,) bool set to the ``seen`` state (4, 4); ``out`` (4, 2, H) gets the positions."""
    for i in range(pos.shape[0]):
        for c in range(2):
            for h in range(pos.shape[2]):
                if moved[i]:
                    x = seen[i, c]
                    vel[i, c, h] = seen[i, 2 + c]
                else:
                    v = (vel[i, c, h] + change[i, c, h]) * factors[i]
                    vel[i, c, h] = v
                    x = pos[i, c, h] + dt * v
                pos[i, c, h] = x
                out[i, c, h] = x


@njit(cache=True)
def _pull(pos, vel, pulled, cursor, body_masses, gain):
    """The cursor's impulse on the ``pulled`` pucks (4,) bool, in place: ``gain (cursor - x) / mass`` per setup."""
    for i in range(pos.shape[0]):
        if pulled[i]:
            for c in range(2):
                for h in range(pos.shape[2]):
                    vel[i, c, h] += gain * (cursor[c] - pos[i, c, h]) / body_masses[i, h]
