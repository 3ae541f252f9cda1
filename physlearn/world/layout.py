"""The 22-float frame layout, named once.

``[cursor_x, cursor_y, held_1..held_4, p1_x, p1_y, p1_vx, p1_vy, ..., p4_vy]``.
Code indexes frames only through these names; nowhere else does arithmetic on
frame columns.
"""

from __future__ import annotations

import numpy as np

from physlearn.world.constants import N_PUCKS

FRAME_SIZE = 22
CURSOR = slice(0, 2)
HELD = slice(2, 2 + N_PUCKS)
PUCKS = slice(2 + N_PUCKS, FRAME_SIZE)
PUCK_STATE_SIZE = 4 * N_PUCKS
#: Within one puck's four values.
PUCK_FIELDS = ("x", "y", "vx", "vy")
POS = slice(0, 2)
VEL = slice(2, 4)

COLUMN_NAMES = (
    ["cursor_x", "cursor_y"]
    + [f"held_{k + 1}" for k in range(N_PUCKS)]
    + [f"p{k + 1}_{field}" for k in range(N_PUCKS) for field in PUCK_FIELDS]
)
assert len(COLUMN_NAMES) == FRAME_SIZE


def puck_view(frames: np.ndarray) -> np.ndarray:
    """The puck block of ``frames`` (..., 22) as a view of shape (..., 4, 4): puck, [x, y, vx, vy]."""
    return frames[..., PUCKS].reshape(*frames.shape[:-1], N_PUCKS, len(PUCK_FIELDS))


#: The held index of a frame in which no puck is held.
NOTHING_HELD = -1


def held_puck(frames: np.ndarray) -> np.ndarray:
    """The held puck (0-3) of each frame (..., 22), or :data:`NOTHING_HELD`: the held flags read back as an index."""
    flags = np.asarray(frames)[..., HELD] > 0.5
    return np.where(flags.any(axis=-1), flags.argmax(axis=-1), NOTHING_HELD)


def held_so_far(frames: np.ndarray) -> np.ndarray:
    """Per frame (T, 4) bool: whether each puck has been held in this or any earlier frame of ``frames`` (T, 22), a
    world's frames from its start. The reference never gives a released puck back its free damping
    (docs/world.md), so these pucks move with the held damping; a frame alone does not show it, its history does."""
    return np.maximum.accumulate(np.asarray(frames)[:, HELD] > 0.5, axis=0)


def pack_frames(
    cursor: np.ndarray, held: np.ndarray, pos: np.ndarray, vel: np.ndarray, out: np.ndarray | None = None
) -> np.ndarray:
    """Assemble frames from parts: cursor (..., 2), held one-hot (..., 4), pos and vel (..., 4, 2)."""
    batch = cursor.shape[:-1]
    if out is None:
        out = np.empty(batch + (FRAME_SIZE,), dtype=np.float64)
    out[..., CURSOR] = cursor
    out[..., HELD] = held
    pucks = out[..., PUCKS].reshape(batch + (N_PUCKS, len(PUCK_FIELDS)))
    if not np.shares_memory(pucks, out):  # out's layout forced a copy: write through a view instead
        pucks = puck_view(out)
    pucks[..., POS] = pos
    pucks[..., VEL] = vel
    return out
