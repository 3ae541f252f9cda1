"""The comparison's figures from its curves: which runs to draw, their mean and 95% band, then viz draws them.

Means and bands are taken after putting every curve on the common frame grid of
:func:`physlearn.evaluation.statistics.common_grid`, with the same 95% t-interval as the report's numbers: over
worlds, each world's seeds averaged first (:func:`~physlearn.evaluation.statistics.world_band`), as the report's
tables and the knowledge figure do; every (world, seed) run is still drawn as a thin line.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np

from physlearn.errors import InputError
from physlearn.evaluation.curves import Curve, world_key
from physlearn.evaluation.statistics import common_grid, mean_band, world_band
from physlearn.methods import BASELINE, METHOD_SPECS, method_order
from physlearn.viz.plots import FRAMES_LABEL, MethodCurves, plot_methods, plot_panels

TEST_LOSS_LABEL = "test loss (weighted MSE)"
TRAINING_LOSS_LABEL = "predictor loss (weighted MSE)"


def select(curves: Iterable[Curve], methods: Sequence[str] | None) -> list[Curve]:
    """The curves of ``methods`` (all when ``None``); asking for an absent method is an error."""
    curves = list(curves)
    if methods is None:
        chosen = curves
    else:
        missing = [m for m in methods if not any(c.method == m for c in curves)]
        if missing:
            raise InputError("methods", f"no curves for {', '.join(missing)}")
        chosen = [c for c in curves if c.method in methods]
    if not chosen:
        raise InputError("curves", "no learning curves to plot")
    return chosen


def method_curves(
    curves: Sequence[Curve], grid: np.ndarray, band: bool = True, over_worlds: bool = True
) -> list[MethodCurves]:
    """What viz draws for ``curves``: per method in display order, every run, the mean and (with ``band``) the
    95% band on ``grid``, over worlds with each world's seeds averaged first
    (:func:`~physlearn.evaluation.statistics.world_band`, the report's tables' statistic) or, with ``over_worlds``
    False, over (world, seed) units; the legend's n counts what the band is over."""
    groups = []
    aggregate = world_band if over_worlds else mean_band
    for method in method_order(c.method for c in curves):
        group = [c for c in curves if c.method == method]
        mean, low, high = aggregate(group, grid)
        runs = [(np.asarray(c.frames, dtype=float), np.asarray(c.test_loss)) for c in group]
        n = len({world_key(c.world) for c in group}) if over_worlds else len(group)
        groups.append(MethodCurves(method, runs, grid, mean, low if band else None, high if band else None, n))
    return groups


def plot_learning_curves(
    curves: Iterable[Curve],
    path: str | Path,
    title: str = "World predictor test loss on a new world",
    methods: Sequence[str] | None = None,
    xlabel: str = FRAMES_LABEL,
) -> Path:
    """Test loss vs frames (or what ``xlabel`` names), one colour per method, mean and 95% band over worlds (Figure
    6.3's counterpart); returns ``path``.

    ``methods`` picks which to draw (e.g. ``("separate", "random")`` for Figure 6.3 itself).
    """
    chosen = select(curves, methods)
    groups = method_curves(chosen, common_grid(chosen))
    return plot_methods(groups, path, title=title, ylabel=TEST_LOSS_LABEL, xlabel=xlabel)


def plot_versus_baseline(
    curves: Iterable[Curve], method: str, path: str | Path, xlabel: str = FRAMES_LABEL, title: str | None = None
) -> Path:
    """The figure ``method``'s row asks for (:class:`~physlearn.methods.BaselineFigure`): it against the baseline,
    mean and 95% band over worlds, of the test loss or the training loss as the row says; returns ``path``."""
    figure = METHOD_SPECS[method].figure
    if figure is None:
        raise InputError("methods", f"{method} has no figure against {BASELINE}")
    chosen = select(curves, (method, BASELINE))
    ylabel = TRAINING_LOSS_LABEL if figure.loss == "training" else TEST_LOSS_LABEL
    groups = method_curves(chosen, common_grid(chosen))
    return plot_methods(groups, path, title=title or figure.title, ylabel=ylabel, xlabel=xlabel)


def plot_concurrent(curves: Iterable[Curve], path: str | Path, title: str | None = None) -> Path:
    """Figure 6.4's counterpart: the predictor's loss while trained concurrently with the curious agent
    ("concurrent") and alongside the baseline, as curves: mean and 95% band over worlds."""
    return plot_versus_baseline(curves, "concurrent", path, title=title)


def plot_per_world(
    curves: Iterable[Curve],
    path: str | Path,
    title: str = "Test loss per world",
    methods: Sequence[str] | None = None,
) -> Path:
    """Small multiples: one panel per world setup, every method in it (thin: seeds; thick: mean).

    No bands here: a world has only a few seeds (with 2, the t factor is 12.7), so a per-world band would be all
    noise; the pooled band is in :func:`plot_learning_curves`. Panels keep their own loss scale: worlds differ in how
    hard they are, and a shared scale would flatten the easy ones; the comparison that matters is between methods
    within a panel.
    """
    chosen = select(curves, methods)
    grid = common_grid(chosen)
    worlds = sorted({world_key(c.world) for c in chosen})
    panels = [(w, method_curves([c for c in chosen if world_key(c.world) == w], grid, band=False)) for w in worlds]
    return plot_panels(panels, path, title=title, ylabel=TEST_LOSS_LABEL)
