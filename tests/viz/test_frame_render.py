"""Drawing one frame: size, placement (y points up), the held ring, and the hidden heavy puck."""

from __future__ import annotations

import numpy as np
import pytest

from physlearn.viz.render import PUCK_COLOURS, render_frame
from physlearn.world.constants import PUCK_RADIUS
from physlearn.world.layout import CURSOR, FRAME_SIZE, HELD, POS, puck_view

PUCK_POSITIONS = [[1.0, 1.0], [2.0, 3.0], [4.0, 2.0], [5.0, 1.0]]


def _frame(held: int | None = None) -> np.ndarray:
    frame = np.zeros(FRAME_SIZE)
    frame[CURSOR] = (3.0, 2.0)
    puck_view(frame)[:, POS] = PUCK_POSITIONS
    if held is not None:
        frame[HELD][held] = 1.0
    return frame


def test_shape_and_dtype():
    image = render_frame(_frame())
    assert image.shape == (400, 600, 3) and image.dtype == np.uint8
    assert render_frame(_frame(), width=300, height=200).shape == (200, 300, 3)


def test_pucks_are_drawn_where_they_are_with_y_up():
    image = render_frame(_frame())
    scale = 100  # pixels per metre at 600 x 400
    for k, (x, y) in enumerate(PUCK_POSITIONS):
        # Off the centre, where the letter is, but well inside the disc.
        column, row = int((x + 0.6 * PUCK_RADIUS) * scale), int((4.0 - y) * scale)
        assert tuple(image[row, column]) == PUCK_COLOURS[k], f"puck {k}"


def test_held_puck_gets_a_ring():
    plain, held = render_frame(_frame()), render_frame(_frame(held=2))
    changed = np.argwhere((plain != held).any(axis=-1))
    assert len(changed) > 0
    x, y = PUCK_POSITIONS[2]
    centre = np.array([(4.0 - y) * 100, x * 100])
    distance = np.linalg.norm(changed - centre, axis=1)
    assert distance.min() > PUCK_RADIUS * 100 - 2 and distance.max() < PUCK_RADIUS * 100 + 15


def test_heavy_puck_is_hidden_unless_asked():
    plain = render_frame(_frame())
    np.testing.assert_array_equal(plain, render_frame(_frame(), heavy="same"))
    assert not np.array_equal(plain, render_frame(_frame(), heavy="B"))


def test_cursor_is_drawn():
    frame = _frame()
    moved = frame.copy()
    moved[CURSOR] = (0.6, 3.4)
    assert not np.array_equal(render_frame(frame), render_frame(moved))


def test_bad_frame_shape():
    with pytest.raises(ValueError, match="shape"):
        render_frame(np.zeros(21))
