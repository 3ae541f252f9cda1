"""A method is its row: one added to the method table reaches the report, its table and its figures unaided."""

from __future__ import annotations

import numpy as np
from PIL import Image

from physlearn import methods
from physlearn.evaluation.report import write_report
from physlearn.methods import METHOD_SPECS, PLAY_ONLY, BaselineFigure, MethodSpec
from tests.evaluation.test_report import WORLDS, make_curves, section, table_rows

#: A colour no other row or spare colour uses, to find the new method's pixels in the figures.
MAGENTA = (255, 0, 255)


def magenta_pixels(path) -> int:
    with Image.open(path) as image:
        rgb = np.asarray(image.convert("RGB")).astype(int)
    return int(np.sum(np.all(np.abs(rgb - MAGENTA) < 8, axis=-1)))


def test_a_row_added_to_the_table_appears_in_the_report(tmp_path, monkeypatch):
    row = MethodSpec(
        "tidy",
        player="agent",
        signal=None,
        phases=(PLAY_ONLY,),
        role="control",
        colour="#ff00ff",
        figure=BaselineFigure("tidy_vs_random.png", "Tidy vs random", "Tidy agent vs random agent (band over worlds)"),
    )
    monkeypatch.setitem(METHOD_SPECS, row.name, row)
    curves = make_curves({"separate": 2.0, "random": 1.0, "tidy": 3.0})
    text = write_report(tmp_path, curves, title="with a new row", config={"worlds": list(WORLDS)}).read_text()

    # In the table's order: the new row comes after the table's own methods, not alphabetically among them.
    assert [cells[0] for cells in table_rows(section(text, "Results"))] == ["separate", "random", "tidy"]
    assert methods.method_order(["tidy", "random", "separate"]) == ["separate", "random", "tidy"]
    # Its own figure against the baseline, captioned as its row says, and its colour in the shared figures.
    assert "![Tidy agent vs random agent (band over worlds)](tidy_vs_random.png)" in text
    assert magenta_pixels(tmp_path / "tidy_vs_random.png") > 100
    assert magenta_pixels(tmp_path / "curves.png") > 100


def test_without_the_row_the_same_curves_get_no_figure_or_colour(tmp_path):
    """The control for the test above: the figure and the colour came from the row."""
    curves = make_curves({"separate": 2.0, "random": 1.0, "tidy": 3.0})
    text = write_report(tmp_path, curves, title="unknown method", config={"worlds": list(WORLDS)}).read_text()
    assert "tidy_vs_random.png" not in text
    assert magenta_pixels(tmp_path / "curves.png") == 0
    assert "tidy" not in METHOD_SPECS
