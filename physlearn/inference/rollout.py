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

import torch

from physlearn.models.relational import EDGES, MIN_DISTANCE, PAIR_OF_EDGE, damping_factors
from physlearn.models.world_latent import pair_coefficients
from physlearn.world.constants import DT, N_PUCKS
from physlearn.world.setups import PAIRS

_FIRST = [i for i, _ in PAIRS]
_SECOND = [j for _, j in PAIRS]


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
