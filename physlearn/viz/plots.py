"""Learning-curve figures drawn from arrays: one colour per method, thin lines per run, a mean and its band.

This module draws and nothing else: what to draw (which runs, their mean and 95% band on a common frame grid) is
computed by :mod:`physlearn.evaluation.figures`, which hands it over as :class:`MethodCurves`. So viz never imports
evaluation, and the statistics live in one place.

Figures are built with matplotlib's object-oriented API on a bare :class:`Figure` (rendered by the Agg canvas),
never through pyplot, so nothing needs a screen and no global backend or figure state is touched (safe inside a
running experiment or a test run). Every file is written atomically: a failed plot leaves an earlier PNG in place.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from physlearn.atomic import atomic_output
from physlearn.errors import InputError
from physlearn.methods import METHOD_SPECS

DPI = 110
FRAMES_LABEL = "frames of experience"
#: The x axis of Figure 6.3's protocol, whose chains continue on recorded sets for epochs.
EPOCHS_LABEL = "epochs of continued training (all loops)"
#: What a report's x axis counts (``write_report``'s ``x_unit``) -> its axis label and phrase.
X_UNITS = {"frames": FRAMES_LABEL, "epochs": EPOCHS_LABEL}
#: Colours for methods whose row names none (a method's own colour is in its row, the same in every figure).
_OTHER_COLOURS = ("tab:purple", "tab:brown", "tab:pink", "tab:olive", "tab:cyan", "tab:red")


@dataclass
class MethodCurves:
    """One method's share of a set of axes.

    Fields:
      method: the method's name (it picks the colour and the legend label).
      runs: each run's (frames, loss) arrays, drawn as thin lines.
      grid: the frames the mean and band are given on.
      mean: the mean loss over runs at ``grid``, drawn thick.
      low, high: the 95% band at ``grid``, shaded; ``None`` draws no band.
      band_n: how many values the mean and band are taken over (the legend's n), e.g. worlds when each world's
        runs are averaged first; ``None``: one per run.
    """

    method: str
    runs: list[tuple[np.ndarray, np.ndarray]]
    grid: np.ndarray
    mean: np.ndarray
    low: np.ndarray | None = None
    high: np.ndarray | None = None
    band_n: int | None = None


def method_colour(method: str, methods: Sequence[str]) -> str:
    """The colour of the method's row (:data:`physlearn.methods.METHOD_SPECS`), or one from a spare cycle for
    methods without one (read at call time, so a row added to the table brings its colour)."""
    colours = {name: spec.colour for name, spec in METHOD_SPECS.items() if spec.colour is not None}
    if method in colours:
        return colours[method]
    others = [m for m in methods if m not in colours]
    return _OTHER_COLOURS[others.index(method) % len(_OTHER_COLOURS)]


def _draw(ax: Axes, groups: Sequence[MethodCurves], methods: Sequence[str]) -> None:
    """On one axes: a thin line per run and a thick mean per method, with its shaded band when it has one
    (labels then carry n, since the band's width depends on it)."""
    for group in groups:
        colour = method_colour(group.method, methods)
        for frames, loss in group.runs:
            ax.plot(frames, loss, color=colour, linewidth=0.7, alpha=0.35)
        banded = group.low is not None and group.high is not None
        if banded:
            ax.fill_between(group.grid, group.low, group.high, color=colour, alpha=0.2, linewidth=0)
        n = len(group.runs) if group.band_n is None else group.band_n
        label = f"{group.method} (n={n})" if banded else group.method
        ax.plot(group.grid, group.mean, color=colour, linewidth=2.4, label=label)


def _unique_legend_entries(axes: Iterable[Axes]) -> tuple[list, list[str]]:
    """Legend handles over all panels, one per method (a panel may lack some methods)."""
    entries: dict[str, object] = {}
    for ax in axes:
        for handle, label in zip(*ax.get_legend_handles_labels()):
            entries.setdefault(label, handle)
    return list(entries.values()), list(entries)


def _save(fig: Figure, path: str | Path) -> Path:
    path = Path(path)
    with atomic_output(path) as temp:
        fig.savefig(temp, format="png", dpi=DPI)
    return path


def plot_methods(
    groups: Sequence[MethodCurves], path: str | Path, *, title: str, ylabel: str, xlabel: str = FRAMES_LABEL
) -> Path:
    """Every method on one axes (the counterpart of dissertation Figures 6.3 and 6.4); returns ``path``. The legend
    says the groups' means and bands are over worlds (:func:`physlearn.evaluation.figures.method_curves`)."""
    if not groups:
        raise InputError("curves", "no learning curves to plot")
    methods = [g.method for g in groups]
    fig = Figure(figsize=(8, 5), layout="constrained")
    ax = fig.add_subplot()
    _draw(ax, groups, methods)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(title="mean and 95% band over worlds; thin: each world x seed", fontsize=9, title_fontsize=8)
    return _save(fig, path)


def plot_panels(
    panels: Sequence[tuple[str, Sequence[MethodCurves]]], path: str | Path, *, title: str, ylabel: str
) -> Path:
    """Small multiples: one titled panel per entry, each with its own loss scale; returns ``path``."""
    if not panels:
        raise InputError("curves", "no learning curves to plot")
    methods = list(dict.fromkeys(g.method for _, groups in panels for g in groups))
    columns = math.ceil(math.sqrt(len(panels)))
    rows = math.ceil(len(panels) / columns)
    fig = Figure(figsize=(3.4 * columns + 1.2, 2.7 * rows + 0.6), layout="constrained")
    axes = fig.subplots(rows, columns, squeeze=False)
    for ax, (name, groups) in zip(axes.flat, panels):
        _draw(ax, groups, methods)
        ax.set_title(name, fontsize=8)
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=7)
    for ax in list(axes.flat)[len(panels) :]:
        ax.set_visible(False)
    fig.supxlabel(FRAMES_LABEL)
    fig.supylabel(ylabel)
    fig.suptitle(title)
    fig.legend(*_unique_legend_entries(axes.flat), loc="outside right upper", fontsize=9)
    return _save(fig, path)
