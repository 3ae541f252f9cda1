"""The hidden pair forces: ``G M_i M_j / r^2`` along the line between two pucks (positive attracts).

Compiled with numba: one pass over the six pairs of every world, summed in a fixed order, so a
world's forces never depend on the batch it is in.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def _accelerations(pos, strengths, masses, out):
    n_worlds, n_pucks = pos.shape[0], pos.shape[1]
    for m in range(n_worlds):
        for i in range(n_pucks):
            ax = 0.0
            ay = 0.0
            for j in range(n_pucks):
                g = strengths[m, i, j]
                if j == i or g == 0.0:
                    continue
                dx = pos[m, j, 0] - pos[m, i, 0]
                dy = pos[m, j, 1] - pos[m, i, 1]
                r2 = dx * dx + dy * dy
                if r2 == 0.0:  # coincident centres: no direction, so no force (loaders refuse such frames)
                    continue
                scale = g * masses[m, j] / (r2 * math.sqrt(r2))
                ax += scale * dx
                ay += scale * dy
            out[m, i, 0] = ax
            out[m, i, 1] = ay


def pair_accelerations(pos: np.ndarray, strengths: np.ndarray, masses: np.ndarray) -> np.ndarray:
    """Accelerations (M, 4, 2) of every puck: a_i = sum_j G_ij M_j (p_j - p_i) / r^3 (body masses)."""
    out = np.empty_like(pos)
    _accelerations(pos, strengths, masses, out)
    return out
