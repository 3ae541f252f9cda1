"""The comparison's figures from curves: readable PNGs that depend on their data, method selection, atomic writes."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from physlearn.errors import InputError
from physlearn.evaluation import figures
from physlearn.evaluation.curves import Curve
from physlearn.evaluation.figures import method_curves, plot_concurrent, plot_learning_curves, plot_per_world
from physlearn.evaluation.statistics import mean_band, world_band, world_means
from physlearn.viz.plots import DPI

WORLDS = ([0, 3, 0, 3, -3, 0, "B"], [0, 0, 0, 0, 0, 0, "same"])
FRAMES = [0, 1000, 2000, 3000]


def make_curves(rate: dict[str, float]) -> list[Curve]:
    curves = []
    for world in WORLDS:
        for seed in (0, 1):
            for method, r in rate.items():
                losses = 0.3 * np.exp(-r * np.array(FRAMES) / 3000) + 0.01 * seed
                curves.append(Curve(method, list(world), seed, FRAMES, losses.tolist()))
    return curves


def pixels(path) -> np.ndarray:
    with Image.open(path) as image:
        assert image.format == "PNG"
        return np.asarray(image.convert("RGB"))


@pytest.mark.parametrize("plot", [plot_learning_curves, plot_per_world, plot_concurrent])
def test_writes_png_that_depends_on_the_data(tmp_path, plot):
    slow = plot(make_curves({"concurrent": 0.5, "random": 0.5}), tmp_path / "slow.png")
    fast = plot(make_curves({"concurrent": 2.0, "random": 0.5}), tmp_path / "fast.png")
    a, b = pixels(slow), pixels(fast)
    assert a.shape == b.shape and a.shape[0] > 300
    assert a.std() > 0, "blank image"
    assert np.mean(np.any(a != b, axis=-1)) > 0.001
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fast.png", "slow.png"]


def test_png_carries_the_dpi(tmp_path):
    path = plot_learning_curves(make_curves({"separate": 1.0, "random": 0.5}), tmp_path / "c.png")
    with Image.open(path) as image:
        assert round(image.info["dpi"][0]) == DPI


def test_selecting_methods_changes_the_plot(tmp_path):
    curves = make_curves({"separate": 2.0, "random": 0.5, "passive": 0.2})
    everything = pixels(plot_learning_curves(curves, tmp_path / "all.png"))
    two = pixels(plot_learning_curves(curves, tmp_path / "two.png", methods=("separate", "random")))
    assert np.any(everything != two)
    # Grey (passive) pixels appear only when passive is drawn.
    grey = lambda im: np.sum(np.all(np.abs(im.astype(int) - (127, 127, 127)) < 6, axis=-1))  # noqa: E731
    assert grey(everything) > grey(two)


def test_absent_method_is_an_error(tmp_path):
    with pytest.raises(InputError, match="concurrent"):
        plot_concurrent(make_curves({"separate": 1.0, "random": 0.5}), tmp_path / "c.png")
    assert list(tmp_path.iterdir()) == []


def test_failed_plot_keeps_the_existing_file(tmp_path):
    path = tmp_path / "curves.png"
    path.write_bytes(b"precious")
    with pytest.raises(InputError):
        plot_learning_curves([], path)
    assert path.read_bytes() == b"precious"


def test_mean_band_is_the_t_interval():
    curves = [Curve("random", list(WORLDS[0]), s, [0, 1], [v, v]) for s, v in enumerate((1.0, 2.0, 3.0))]
    mean, lo, hi = mean_band(curves, np.array([0.0, 1.0]))
    assert mean == pytest.approx([2.0, 2.0])
    assert hi - mean == pytest.approx([4.3027 / np.sqrt(3)] * 2)
    assert mean - lo == pytest.approx(hi - mean)


def test_world_band_has_one_value_per_world():
    """2 worlds x 3 seeds: the band is the t-interval of the 2 world means (df 1), not of the 6 curves (df 5)."""
    seeds = {0: (1.0, 2.0, 3.0), 1: (4.0, 5.0, 9.0)}  # world means 2 and 6
    curves = [
        Curve("infogain", list(WORLDS[w]), s, [0, 1], [v, v])
        for w, values in seeds.items()
        for s, v in enumerate(values)
    ]
    grid = np.array([0.0, 1.0])
    assert sorted(world_means(curves, grid)[:, 0].tolist()) == [2.0, 6.0]
    mean, lo, hi = world_band(curves, grid)
    assert mean == pytest.approx([4.0, 4.0])
    assert hi - mean == pytest.approx([12.7062 * np.std([2.0, 6.0], ddof=1) / np.sqrt(2)] * 2)
    assert mean - lo == pytest.approx(hi - mean)
    units = mean_band(curves, grid)
    assert units[0] == pytest.approx([4.0, 4.0]) and not np.allclose(units[2], hi)
    # The figures' groups carry the band they are asked for, and every run still drawn thin.
    (group,) = method_curves(curves, grid)
    assert group.high == pytest.approx(hi) and group.low == pytest.approx(lo) and len(group.runs) == 6
    assert group.band_n == 2  # the legend's n: worlds
    (by_unit,) = method_curves(curves, grid, over_worlds=False)
    assert by_unit.high == pytest.approx(units[2]) and by_unit.band_n == 6


@pytest.mark.parametrize("plot", [plot_learning_curves, plot_concurrent])
def test_the_loss_figures_band_over_worlds(tmp_path, monkeypatch, plot):
    """2 worlds x 3 seeds: the learning-curve and concurrent figures draw the tables' band (over the 2 world means),
    not the band over the 6 (world, seed) curves."""
    curves = [
        Curve(method, list(WORLDS[w]), s, [0, 1], [v, v])
        for method in ("concurrent", "random")
        for w, values in {0: (1.0, 2.0, 3.0), 1: (4.0, 5.0, 9.0)}.items()
        for s, v in enumerate(values)
    ]
    drawn = []
    monkeypatch.setattr(figures, "plot_methods", lambda groups, path, **_: drawn.extend(groups) or path)
    plot(curves, tmp_path / "c.png")
    grid = np.array([0.0, 1.0])
    _, low, high = world_band([c for c in curves if c.method == "random"], grid)
    random = next(g for g in drawn if g.method == "random")
    assert random.band_n == 2 and random.high == pytest.approx(high) and random.low == pytest.approx(low)
