"""Frames checked by meaning, not only by shape: what the pucks world can produce.

A frame file or data set is read from disk, so anything may be in it. Shapes and NaN were already refused; these
checks refuse values no world of this simulator makes, which the observer and the predictor would otherwise score
as if they were physics (a puck at x = 1e30 gave the observer an accuracy of 1.0, coincident pucks divided by zero
in the pair forces):

- **real numbers**: complex frames are refused, not cast (a cast drops the imaginary part);
- **inside the arena**: every puck centre within the free interior (``CENTRE_*`` of
  :mod:`physlearn.world.constants`) widened by :data:`POSITION_MARGIN` on each side, the cursor within the arena
  widened by the same margin (generated sets stay exactly inside the interior and the arena);
- **held flags 0 or 1**, at most one puck held in a frame (one cursor);
- **pucks apart**: no two centres closer than :data:`MIN_CENTRE_DISTANCE` (contacts keep generated pucks more than
  0.2 m apart even when the cursor drags one into another; nearly coincident centres are no world's state).

Each failure is an :class:`~physlearn.errors.InputError` naming the trial, frame and column or pucks.
"""

from __future__ import annotations

import numpy as np

from physlearn.errors import InputError
from physlearn.world.constants import (
    ARENA_HEIGHT,
    ARENA_WIDTH,
    CENTRE_X_MAX,
    CENTRE_X_MIN,
    CENTRE_Y_MAX,
    CENTRE_Y_MIN,
    N_PUCKS,
    PUCK_NAMES,
    PUCK_RADIUS,
)
from physlearn.world.layout import CURSOR, HELD, puck_view

#: How far beyond the free interior (pucks) or the arena (cursor) a position may lie: one puck radius, for frames
#: made by another engine whose contacts let a puck sink further into a wall.
POSITION_MARGIN = PUCK_RADIUS
#: The closest two puck centres may be: a fifth of a radius (generated sets keep them over 0.2 m apart).
MIN_CENTRE_DISTANCE = 0.2 * PUCK_RADIUS

_PUCK_LIMITS = ((CENTRE_X_MIN, CENTRE_X_MAX, "x"), (CENTRE_Y_MIN, CENTRE_Y_MAX, "y"))
_CURSOR_LIMITS = ((0.0, ARENA_WIDTH, "x"), (0.0, ARENA_HEIGHT, "y"))


def _where(field: str, index: tuple, leading: int) -> str:
    """``field[trial][frame]`` for an index into frames of shape (..., T, 22)."""
    return field + "".join(f"[{int(i)}]" for i in index[: leading + 1])


def _check_within(positions: np.ndarray, limits: tuple, what: str, field: str, leading: int) -> None:
    """Refuse a position (..., 2) outside ``limits`` ((low, high, name) per axis) widened by the margin."""
    for axis, (low, high, name) in enumerate(limits):
        values = positions[..., axis]
        low, high = low - POSITION_MARGIN, high + POSITION_MARGIN
        bad = np.argwhere((values < low) | (values > high))
        if len(bad):
            index = tuple(bad[0])
            raise InputError(
                _where(field, index, leading),
                f"{what} at {name} = {values[index]:.6g} m is outside the arena "
                f"([{low:g}, {high:g}] m, a margin of {POSITION_MARGIN} m included)",
            )


def check_real(frames: np.ndarray, field: str) -> None:
    if np.iscomplexobj(frames):
        raise InputError(field, f"frames must be real numbers, got dtype {frames.dtype}")


def check_frame_values(frames: np.ndarray, field: str = "frames") -> None:
    """Refuse frames (..., T, 22) that no world makes (see the module docstring); finite values are assumed."""
    check_real(frames, field)
    leading = frames.ndim - 2
    pucks = puck_view(frames)
    for k in range(N_PUCKS):
        _check_within(pucks[..., k, :2], _PUCK_LIMITS, f"puck {PUCK_NAMES[k]}", field, leading)
    _check_within(frames[..., CURSOR], _CURSOR_LIMITS, "cursor", field, leading)
    held = frames[..., HELD]
    bad = np.argwhere((held != 0) & (held != 1))
    if len(bad):
        index = tuple(bad[0])
        raise InputError(
            _where(field, index, leading), f"held flag of puck {PUCK_NAMES[index[-1]]} is {held[index]:g}, not 0 or 1"
        )
    bad = np.argwhere(held.sum(axis=-1) > 1)
    if len(bad):
        raise InputError(_where(field, tuple(bad[0]), leading), "holds more than one puck (there is one cursor)")
    for i in range(N_PUCKS):
        for j in range(i + 1, N_PUCKS):
            distance = np.hypot(pucks[..., i, 0] - pucks[..., j, 0], pucks[..., i, 1] - pucks[..., j, 1])
            bad = np.argwhere(distance < MIN_CENTRE_DISTANCE)
            if len(bad):
                index = tuple(bad[0])
                raise InputError(
                    _where(field, index, leading),
                    f"pucks {PUCK_NAMES[i]} and {PUCK_NAMES[j]} overlap: centres {distance[index]:.3g} m apart "
                    f"(at least {MIN_CENTRE_DISTANCE:g} m in any world)",
                )
