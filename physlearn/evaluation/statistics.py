"""Statistics of learning curves: AUC, frames-to-reach, 95% intervals, paired comparisons, sign tests, Holm.

The question of dissertation section 6.4: a pre-trained world predictor keeps training on a new world, fed by one of
the methods of :mod:`physlearn.methods`. Each run gives one :class:`~physlearn.evaluation.curves.Curve`. This module
turns a set of curves into numbers:

* per curve: the **final loss** (its last point), the **AUC** (the trapezoid area under loss vs frames divided by
  the frame span, i.e. the mean loss over training: lower means it learned faster *and* ended lower), and the
  **frames needed to reach a target that favours no method**: half way from the unit's common start (every method
  of a (world, seed) unit starts from the same predictor) down to the best final loss among its methods (linearly
  interpolated between evaluations; ``None`` when the curve never gets there). The old target, random's own final
  loss, favoured random by construction (it always reaches it);
* **the world is the unit of independence**: every seed of a world shares its test set, and every unit shares one
  pre-trained predictor and catch agent, so seeds are averaged within a world (per method) before any interval,
  win count or test. ``n`` is the number of worlds;
* per method, over worlds: the mean with a 95% interval;
* per method against ``random`` (and against the ``general`` control arm, which continues the predictor on other,
  random worlds: a difference against it cancels generic learning), paired by world: the mean difference with a
  95% interval, how many worlds the method is lower in, and the **two-sided exact sign test** (binomial, ties left
  out) of that count;
* **Holm's correction** of the sign tests across every comparison of a report (:func:`apply_holm`): within one
  summary by default, across all the report's measures when the report applies it again.

**Intervals.** All intervals are two-sided 95% Student t-intervals on a mean over worlds
(mean +- t_{0.975, n-1} * sd / sqrt(n)). With the world counts this project can afford (of order 10), a bootstrap
percentile interval is known to be too narrow, while the t-interval is the standard choice and near exact once the
per-world differences are roughly symmetric. Frames-to-reach is skewed and censored (some runs never reach the
target), so it is reported as a median with the count that reached, not as a mean. With ``n < 2`` no interval is
given. The intervals are not corrected for multiplicity; the Holm-adjusted sign tests are the corrected statement.

**Frame grids.** Curves of one comparison normally share the same evaluation frames. When they do not, every curve
is linearly interpolated onto one common grid (the union of all evaluation frames inside the span that every curve
covers, from the latest first frame to the earliest last frame) before its AUC is taken, so all AUCs average over
the same span and stay comparable. The final loss is always the curve's own last point; a warning is recorded when
curves end at different frames.

Everything :func:`summarise` returns is plain dicts, lists, strings, numbers and ``None`` so it can be written as
JSON unchanged.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from physlearn.errors import InputError
from physlearn.evaluation.curves import Curve, world_key
from physlearn.methods import BASELINE, GENERAL, method_order

# --------------------------------------------------------------------------------------------
# Per-curve measures
# --------------------------------------------------------------------------------------------


def final_loss(curve: Curve) -> float:
    """The test loss at the curve's last evaluation."""
    return curve.test_loss[-1]


def common_grid(curves: Sequence[Curve]) -> np.ndarray:
    """The frames every curve is compared on: all evaluation frames inside the shared span.

    The span runs from the latest first frame to the earliest last frame, so no curve is ever
    extrapolated. Raises :class:`InputError` when the curves share no frame range at all.
    """
    if not curves:
        raise InputError("curves", "no learning curves given")
    lo = max(curve.frames[0] for curve in curves)
    hi = min(curve.frames[-1] for curve in curves)
    if lo > hi:
        raise InputError("curves", f"frame ranges do not overlap (latest start {lo} > earliest end {hi})")
    inside = {f for curve in curves for f in curve.frames if lo <= f <= hi}
    return np.array(sorted(inside | {lo, hi}), dtype=float)


def on_grid(curve: Curve, grid: np.ndarray) -> np.ndarray:
    """The curve's test loss linearly interpolated at ``grid`` (which must lie in its span)."""
    return np.interp(grid, np.asarray(curve.frames, dtype=float), np.asarray(curve.test_loss))


def mean_over_span(grid: np.ndarray, values: np.ndarray) -> float:
    """Trapezoid area under ``values`` over ``grid`` divided by the span: a mean loss.

    A single point (zero span) has no area; its value is its own mean.
    """
    grid = np.asarray(grid, dtype=float)
    values = np.asarray(values, dtype=float)
    if grid.size == 1:
        return float(values[0])
    area = np.sum((values[1:] + values[:-1]) * 0.5 * np.diff(grid))
    return float(area / (grid[-1] - grid[0]))


def auc(curve: Curve, grid: np.ndarray | None = None) -> float:
    """Normalised area under the curve: its mean test loss over ``grid`` (default: its own frames)."""
    grid = np.asarray(curve.frames, dtype=float) if grid is None else grid
    return mean_over_span(grid, on_grid(curve, grid))


def frames_to_reach(curve: Curve, threshold: float) -> float | None:
    """First frame at which the curve is at or below ``threshold``; ``None`` if it never is.

    Between the last evaluation above the threshold and the first at or below it, the loss is
    taken as linear in frames, so the crossing is interpolated rather than rounded up to the
    next evaluation (which would make coarse evaluation grids look slower than they are).
    """
    losses = np.asarray(curve.test_loss)
    hits = np.flatnonzero(losses <= threshold)
    if hits.size == 0:
        return None
    k = int(hits[0])
    if k == 0:
        return float(curve.frames[0])
    above, below = losses[k - 1], losses[k]
    fraction = (above - threshold) / (above - below)
    return float(curve.frames[k - 1] + fraction * (curve.frames[k] - curve.frames[k - 1]))


# --------------------------------------------------------------------------------------------
# Intervals
# --------------------------------------------------------------------------------------------

#: t_{0.975, df} for df = 1..30 (standard tables, 4 decimals).
_T975 = (
    12.7062, 4.3027, 3.1824, 2.7764, 2.5706, 2.4469, 2.3646, 2.3060, 2.2622, 2.2281,
    2.2010, 2.1788, 2.1604, 2.1448, 2.1314, 2.1199, 2.1098, 2.1009, 2.0930, 2.0860,
    2.0796, 2.0739, 2.0687, 2.0639, 2.0595, 2.0555, 2.0518, 2.0484, 2.0452, 2.0423,
)  # fmt: skip
_Z975 = 1.959963984540054


def t_quantile_975(df: int) -> float:
    """The 97.5% quantile of Student's t with ``df`` degrees of freedom (for 95% intervals).

    scipy is not a dependency, so df 1..30 come from a table and larger df from the
    Cornish-Fisher expansion around the normal quantile (error below 1e-4 for df > 30).
    """
    if df < 1:
        raise ValueError(f"degrees of freedom must be >= 1, got {df}")
    if df <= len(_T975):
        return _T975[df - 1]
    z, v = _Z975, float(df)
    return (
        z
        + (z**3 + z) / (4 * v)
        + (5 * z**5 + 16 * z**3 + 3 * z) / (96 * v**2)
        + (3 * z**7 + 19 * z**5 + 17 * z**3 - 15 * z) / (384 * v**3)
    )


def mean_interval(values: Sequence[float]) -> dict[str, Any]:
    """Mean, sample sd and the 95% t-interval of the mean; the interval is ``None`` for n < 2."""
    data = np.asarray(values, dtype=float)
    n = int(data.size)
    if n == 0:
        return {"n": 0, "mean": None, "sd": None, "ci": None}
    mean = float(data.mean())
    if n < 2:
        return {"n": 1, "mean": mean, "sd": None, "ci": None}
    sd = float(data.std(ddof=1))
    half = t_quantile_975(n - 1) * sd / math.sqrt(n)
    return {"n": n, "mean": mean, "sd": sd, "ci": [mean - half, mean + half]}


def excludes_zero(stats: Mapping[str, Any]) -> bool:
    """Whether a 95% interval lies wholly on one side of 0 (no interval: False)."""
    ci = stats.get("ci")
    return ci is not None and (ci[0] > 0 or ci[1] < 0)


def _band(values: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pointwise mean and 95% t-band over the rows of ``values`` (n, G); one row gives a zero-width band."""
    mean = values.mean(axis=0)
    if len(values) < 2:
        return mean, mean, mean
    half = t_quantile_975(len(values) - 1) * values.std(axis=0, ddof=1) / math.sqrt(len(values))
    return mean, mean - half, mean + half


def mean_band(curves: Sequence[Curve], grid: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pointwise mean and 95% t-band of the curves on ``grid``, one curve one value; one curve gives a zero-width
    band."""
    return _band(np.stack([on_grid(curve, grid) for curve in curves]))


def world_means(curves: Sequence[Curve], grid: np.ndarray) -> np.ndarray:
    """One row (W, G) per world on ``grid``: the mean of that world's curves (its seeds), worlds in
    :func:`~physlearn.evaluation.curves.world_key` order; the curve counterpart of the tables' per-world rows."""
    by_world: dict[str, list[np.ndarray]] = {}
    for curve in curves:
        by_world.setdefault(world_key(curve.world), []).append(on_grid(curve, grid))
    return np.stack([np.mean(by_world[w], axis=0) for w in sorted(by_world)])


def world_band(curves: Sequence[Curve], grid: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pointwise mean and 95% t-band over worlds (each world's seeds averaged first, :func:`world_means`): the
    interval the report's tables quote, taken point by point, so a plotted band and a quoted interval mean the same
    thing. One world gives a zero-width band."""
    return _band(world_means(curves, grid))


# --------------------------------------------------------------------------------------------
# Tests: the sign test and Holm's correction
# --------------------------------------------------------------------------------------------


def sign_test(wins: int, losses: int) -> float:
    """Two-sided exact binomial sign test of ``wins`` against ``losses`` (ties left out): the p-value.

    Under "no difference" each non-tied world is a win with probability 1/2, so
    p = min(1, 2 P(X <= min(wins, losses))) with X ~ Binomial(wins + losses, 1/2); no non-tied world gives 1.
    """
    n = wins + losses
    if n == 0:
        return 1.0
    k = min(wins, losses)
    tail = sum(math.comb(n, i) for i in range(k + 1)) / 2**n
    return min(1.0, 2.0 * tail)


def holm(p_values: Sequence[float]) -> list[float]:
    """Holm's step-down adjusted p-values (same order as given), controlling the family-wise error rate.

    Sorted ascending, the k-th smallest (k from 0) is multiplied by (m - k), made non-decreasing along the order and
    capped at 1; a comparison is significant at level a when its adjusted p-value is <= a.
    """
    m = len(p_values)
    order = sorted(range(m), key=lambda i: p_values[i])
    adjusted = [0.0] * m
    running = 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (m - rank) * p_values[i]))
        adjusted[i] = running
    return adjusted


#: The family-wise level Holm's correction is stated at.
HOLM_LEVEL = 0.05


def comparisons(summary: Mapping[str, Any]) -> list[dict[str, Any]]:
    """The paired comparisons of a summary (vs random and vs general, final loss and AUC), as mutable records."""
    found = []
    for key in ("vs_random", "vs_general"):
        for versus in summary.get(key, {}).values():
            for measure in PAIRED_MEASURES:
                found.append(versus[measure])
    return found


def apply_holm(summaries: Sequence[Mapping[str, Any]], family: str) -> int:
    """Holm-adjust the sign tests of every paired comparison in ``summaries`` as one family; returns its size.

    Each comparison gets ``holm_p``, and each summary's ``holm`` says the family's size and scope; the report calls
    this once over all its measures so the correction covers every comparison it states.
    """
    records = [record for summary in summaries for record in comparisons(summary)]
    for record, adjusted in zip(records, holm([r["sign_p"] for r in records])):
        record["holm_p"] = adjusted
    for summary in summaries:
        summary["holm"] = {"family": len(records), "scope": family, "level": HOLM_LEVEL}
    return len(records)


# --------------------------------------------------------------------------------------------
# Summary
# --------------------------------------------------------------------------------------------

#: The per-curve measures compared in pairs.
PAIRED_MEASURES = ("final_loss", "auc")
#: Where between the common start and the best final loss the frames-to-reach target sits.
REACH_FRACTION = 0.5


def _index_by_unit(curves: Sequence[Curve]) -> dict[str, dict[tuple[str, int], Curve]]:
    """method -> unit -> curve; two curves for one (method, world, seed) are an input error."""
    index: dict[str, dict[tuple[str, int], Curve]] = {}
    for curve in curves:
        units = index.setdefault(curve.method, {})
        if curve.unit in units:
            raise InputError(
                "curves", f"two curves for method {curve.method!r}, world {curve.unit[0]}, seed {curve.seed}"
            )
        units[curve.unit] = curve
    return index


def reach_target(unit_curves: Sequence[Curve]) -> float | None:
    """The frames-to-reach target of one (world, seed) unit, favouring no method: ``REACH_FRACTION`` of the way
    from the common start (the mean first loss of the unit's curves, which start from one predictor) down to the
    best final loss among the methods; ``None`` when no method ended below the start."""
    start = float(np.mean([c.test_loss[0] for c in unit_curves]))
    best = min(final_loss(c) for c in unit_curves)
    if best >= start:
        return None
    return start - REACH_FRACTION * (start - best)


def _unit_rows(index: Mapping[str, Mapping[tuple[str, int], Curve]], grid: np.ndarray) -> list[dict[str, Any]]:
    """One row per curve: its measures and its unit's frames-to-reach target."""
    units = sorted({unit for curves in index.values() for unit in curves})
    targets = {u: reach_target([index[m][u] for m in index if u in index[m]]) for u in units}
    rows = []
    for method in method_order(index):
        for unit in sorted(index[method]):
            curve = index[method][unit]
            target = targets[unit]
            rows.append(
                {
                    "method": method,
                    "world": curve.world,
                    "seed": curve.seed,
                    "final_loss": final_loss(curve),
                    "auc": auc(curve, grid),
                    "threshold": target,
                    "frames_to_reach": None if target is None else frames_to_reach(curve, target),
                }
            )
    return rows


def _world_rows(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Seeds averaged within each (method, world): the world is the unit of independence (every seed of a world
    shares its test set and the one pre-trained predictor and agent).

    Frames to reach is the mean over the world's seeds with a target, or ``None`` (never reached) when any of them
    never reached it, so a world counts as reached only when all its seeds did.
    """
    groups: dict[tuple[str, str], list[Mapping[str, Any]]] = {}
    for row in rows:
        groups.setdefault((row["method"], world_key(row["world"])), []).append(row)
    out = []
    for (method, world), group in groups.items():
        eligible = [r["frames_to_reach"] for r in group if r["threshold"] is not None]
        reach = None if not eligible or any(f is None for f in eligible) else float(np.mean(eligible))
        out.append(
            {
                "method": method,
                "world": json.loads(world),
                "seeds": len(group),
                "final_loss": float(np.mean([r["final_loss"] for r in group])),
                "auc": float(np.mean([r["auc"] for r in group])),
                "has_target": bool(eligible),
                "frames_to_reach": reach,
            }
        )
    return out


def _reach_stats(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Median frames-to-reach over worlds with a target, counting never-reached as infinite.

    Never-reached worlds are censored, not missing: dropping them would flatter a method that
    often fails, so they enter the median as +inf (a median of ``None`` means most never got there).
    """
    eligible = [row["frames_to_reach"] for row in rows if row["has_target"]]
    reached = [f for f in eligible if f is not None]
    median = float(np.median([math.inf if f is None else f for f in eligible])) if eligible else math.inf
    return {"n": len(eligible), "reached": len(reached), "median": median if math.isfinite(median) else None}


def _method_stats(world_rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    return {
        "n": len(world_rows),
        "units": int(sum(row["seeds"] for row in world_rows)),
        "final_loss": mean_interval([row["final_loss"] for row in world_rows]),
        "auc": mean_interval([row["auc"] for row in world_rows]),
        "frames_to_reach": _reach_stats(world_rows),
    }


def paired(method_values: Sequence[float], random_values: Sequence[float]) -> dict[str, Any]:
    """Method vs a reference over the same worlds: both means, the mean difference, wins/ties/losses and the
    two-sided sign test's p-value (``holm_p`` is added when the report's family is known)."""
    diffs = np.asarray(method_values) - np.asarray(random_values)
    wins, losses = int(np.sum(diffs < 0)), int(np.sum(diffs > 0))
    return {
        "method": mean_interval(method_values),
        "random": mean_interval(random_values),
        "difference": mean_interval(diffs),
        "wins": wins,
        "ties": int(np.sum(diffs == 0)),
        "losses": losses,
        "sign_p": sign_test(wins, losses),
    }


def _versus(rows: Sequence[Mapping[str, Any]], method: str, reference: str) -> dict[str, Any]:
    """Paired comparison of ``method`` with ``reference`` over the worlds both have (seeds averaged first)."""
    by_world = {world_key(r["world"]): r for r in rows if r["method"] == method}
    baseline = {world_key(r["world"]): r for r in rows if r["method"] == reference}
    worlds = sorted(set(by_world) & set(baseline))
    return {
        "n": len(worlds),
        "reference": reference,
        **{
            measure: paired([by_world[w][measure] for w in worlds], [baseline[w][measure] for w in worlds])
            for measure in PAIRED_MEASURES
        },
    }


def _warnings(
    curves: Sequence[Curve], index: Mapping[str, Mapping[tuple[str, int], Curve]], grid: np.ndarray
) -> list[str]:
    notes = []
    if len({tuple(c.frames) for c in curves}) > 1:
        notes.append(
            f"curves have different evaluation frames; AUCs use a common grid over frames "
            f"{grid[0]:g}-{grid[-1]:g} (each curve linearly interpolated, longer curves truncated)"
        )
    if len({c.frames[-1] for c in curves}) > 1:
        notes.append("curves end at different frames, so final losses are not all at the same amount of experience")
    baseline = index.get(BASELINE)
    if baseline is None:
        notes.append(f'no "{BASELINE}" curves: no paired comparison')
    else:
        for method in method_order(index):
            missing = len(set(index[method]) - set(baseline))
            if missing:
                notes.append(
                    f"{method}: {missing} unit(s) have no {BASELINE} curve and are left out of the paired comparison"
                )
    return notes


def summarise(curves: Sequence[Curve]) -> dict[str, Any]:
    """Everything the report needs, as JSON-serialisable dicts and lists.

    Keys: ``methods`` (display order), ``worlds``, ``seeds``, ``n_units``, ``n_worlds``, ``frames`` (first and last
    frame of the AUC grid), ``interval`` (how intervals were computed), ``per_unit`` (one row per curve),
    ``per_world`` (seeds averaged within each method and world), ``per_method`` (method -> n worlds, units,
    final_loss, auc, frames_to_reach over worlds), ``vs_random`` (method -> paired final_loss and auc over worlds,
    with sign tests, for every method but random), ``vs_general`` (the same against the ``general`` control arm,
    when present: the gain beyond generic learning), ``holm`` (the correction within this summary) and
    ``warnings``.
    """
    curves = list(curves)
    grid = common_grid(curves)
    index = _index_by_unit(curves)
    methods = method_order(index)
    rows = _unit_rows(index, grid)
    world_rows = _world_rows(rows)
    worlds = sorted({world_key(c.world) for c in curves})
    summary = {
        "methods": methods,
        "worlds": [json.loads(w) for w in worlds],
        "seeds": sorted({c.seed for c in curves}),
        "n_units": len({c.unit for c in curves}),
        "n_worlds": len(worlds),
        "frames": [float(grid[0]), float(grid[-1])],
        "interval": (
            "95% Student t-interval on the mean over worlds (each world's seeds averaged first: "
            "the world is the unit of independence)"
        ),
        "reach_target": (
            f"to reach {REACH_FRACTION:g} of the way from the unit's common start to the best final loss "
            "among its methods (a target that favours no method)"
        ),
        "per_unit": rows,
        "per_world": world_rows,
        "per_method": {m: _method_stats([r for r in world_rows if r["method"] == m]) for m in methods},
        "vs_random": {m: _versus(world_rows, m, BASELINE) for m in methods if m != BASELINE and BASELINE in index},
        "vs_general": {m: _versus(world_rows, m, GENERAL) for m in methods if m != GENERAL and GENERAL in index},
        "warnings": _warnings(curves, index, grid),
    }
    apply_holm([summary], "this table")
    return summary
