"""The report's world identification: per method, what its learner's z says about the world, where it is still
incomplete.

A unit with a setup-conditioned predictor (:mod:`physlearn.training.world_identification`) records in its
``summary.json``, keyed by frames of the followed world, ``identification_regret`` (the loss with z as inferred minus
with z true), ``judgement_accuracy`` (``force``: share of the six pairs right; ``mass``: heavy puck right) and once
``headroom_world_specific`` (prior mixture minus oracle). This module averages them per method over its units (worlds
and seeds together) for ``summary.json``'s ``identification`` and the report's table, with people's accuracies after
one 1,800-frame trial (Bramley et al. 2018, experiment 1) beside them.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from physlearn.evaluation.identification import plot_accuracy
from physlearn.evaluation.verdicts import fmt
from physlearn.methods import method_order
from physlearn.observer.strategies import people

#: The judgement curve's file in the report's directory.
FIGURE = "identification.png"
#: What the ideal observer's row of a method adds to its name.
IDEAL_ROW = ": ideal observer"
#: The questions of ``judgement_accuracy``.
QUESTIONS = ("force", "mass")


def _mean_by_frames(tables: Sequence[Mapping[str, float]]) -> dict[str, float]:
    """Per frames key, the mean over the tables that reach it, ordered by frames."""
    keys = sorted({k for t in tables for k in t}, key=int)
    return {k: float(np.mean([t[k] for t in tables if k in t])) for k in keys}


def identification_summary(units: Mapping[str, Sequence[Mapping[str, Any]]]) -> dict[str, Any]:
    """Per method whose units measured identification: the units, and the means over them of each measure by
    frames (and of the headroom); empty when no unit did (unconditioned predictors)."""
    out = {}
    for method in method_order(units):
        rows = [s for s in units[method] if s.get("judgement_accuracy") is not None]
        if not rows:
            continue
        headroom = [s["headroom_world_specific"] for s in rows if s.get("headroom_world_specific") is not None]
        out[method] = {
            "units": len(rows),
            "identification_regret": _mean_by_frames([s["identification_regret"] for s in rows]),
            "judgement_accuracy": {q: _mean_by_frames([s["judgement_accuracy"][q] for s in rows]) for q in QUESTIONS},
            "headroom_world_specific": float(np.mean(headroom)) if headroom else None,
        }
        ideal = [s["ideal_judgement_accuracy"] for s in rows if s.get("ideal_judgement_accuracy")]
        if ideal:  # the ideal observer on the same frames
            out[method]["ideal_judgement_accuracy"] = {q: _mean_by_frames([i[q] for i in ideal]) for q in QUESTIONS}
            out[method]["ideal_units"] = len(ideal)
    return out


def _accuracies(method: str, summary: Mapping[str, Any]) -> list[tuple[str, Mapping[str, Any], int]]:
    """(row name, accuracy by question, units) of a method: its learner's, and the ideal observer's on its frames."""
    rows = [(method, summary["judgement_accuracy"], summary["units"])]
    if "ideal_judgement_accuracy" in summary:
        rows.append((f"{method}{IDEAL_ROW}", summary["ideal_judgement_accuracy"], summary["ideal_units"]))
    return rows


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    return "\n".join([*lines, *("| " + " | ".join(row) + " |" for row in rows)])


def identification_section(
    units: Mapping[str, Sequence[Mapping[str, Any]]], out_dir: str | Path | None = None
) -> str | None:
    """The report's section (markdown) from the units' summaries, with the judgement curve drawn into
    ``out_dir``/:data:`FIGURE` where given; None when no unit measured identification."""
    summary = identification_summary(units)
    if not summary:
        return None
    reference = people()["judgement_accuracy_experiment_1"]
    figure = []
    if out_dir is not None:
        curves = {name: a for method, s in summary.items() for name, a, _ in _accuracies(method, s)}
        ideal = [name for name in curves if name.endswith(IDEAL_ROW)]
        title = "Judgement accuracy against frames of the followed world (learner's z; ideal observer dashed)"
        plot_accuracy(curves, reference, Path(out_dir) / FIGURE, title, dashed=ideal)
        figure = ["", f"![judgement accuracy against frames of the followed world]({FIGURE})"]
    frames = sorted({f for s in summary.values() for f in s["identification_regret"]}, key=int)
    accuracy_rows, regret_rows = [], []
    for method, s in summary.items():
        for name, accuracy, n in _accuracies(method, s):
            cells = [
                f"{fmt(accuracy['force'].get(f))} / {fmt(accuracy['mass'].get(f))}" if f in accuracy["force"] else "-"
                for f in frames
            ]
            accuracy_rows.append([name, str(n), *cells])
        regret = [fmt(s["identification_regret"].get(f)) if f in s["identification_regret"] else "-" for f in frames]
        regret_rows.append([method, str(s["units"]), fmt(s["headroom_world_specific"]), *regret])
    people_line = "; ".join(
        f"{condition} {fmt(reference['force'][condition])} / {fmt(reference['mass'][condition])}"
        for condition in ("passive", "active", "yoked")
    )
    return "\n".join(
        [
            "The conditioned predictor's world z, inferred online from one followed world of each unit's play "
            "(`active.identification`; the unit's predictor learns and predicts with it), scored at the frames of "
            "that world seen: where identification is still incomplete (the ideal observer names a setup within "
            "about 120-240 frames of passive play). Means over each method's units (worlds and seeds together); a "
            "column a unit's followed world did not reach is averaged over the units that reached it.",
            "",
            "Judgement accuracy read from z, force / mass (share of the six pairs; heavy puck or none), by frames:",
            "",
            _table(["method", "units", *(f"{f} frames" for f in frames)], accuracy_rows),
            *figure,
            "",
            f"People after one 1,800-frame trial, force / mass (Bramley et al. 2018, experiment 1): {people_line}. "
            "The learned methods read noise-free frames; people and the ideal observer (rows `: ideal observer`, on "
            "the same frames, where `active.identification.ideal_hypotheses` runs it) see them through noise.",
            "",
            "Identification regret (the unit's test loss with z as inferred minus with z true, the network as it was "
            "then) by frames, beside the world-specific headroom (the prior-mixture simulator's loss minus the "
            "oracle's on the unit's test windows: what knowing the world is worth to a perfect predictor):",
            "",
            _table(["method", "units", "headroom", *(f"{f} frames" for f in frames)], regret_rows),
        ]
    )
