"""The cross-play test in numbers and words: the matrix of learners by plays, and the verdict on other methods' play.

Rows are learner methods (each unit's final predictor), columns the plays (each method's final policy playing fresh
held-out trials of the world, :mod:`physlearn.experiments.cross_play`) and the units' own test set, the passive +
scripted-interactor trials every curve is scored on. A cell is a learner's loss on a column: seeds averaged within a
world first (the world is the unit of independence, as in :mod:`physlearn.evaluation.statistics`), then the mean
over worlds. The verdict reads each learner on the plays it did not make. A method is compared with the baseline
on the play columns that neither made (both diagonals left out; the test-set column too, half of which is passive
play): each learner's mean over those same columns, paired by world (:func:`~physlearn.evaluation.statistics.paired`:
mean difference and its 95% interval, worlds lower, sign test), Holm's correction over the methods compared. The columns
must be the same for both: plays differ far more in difficulty than learners do (a play that holds a puck most of
the time costs every learner three times the loss), so a mean that leaves out only the method's own column would
let a method with the hardest play beat the baseline by leaving that column out. Each learner's mean over all
other methods' plays is shown in the table, not compared.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from physlearn.evaluation.curves import world_key
from physlearn.evaluation.statistics import HOLM_LEVEL, excludes_zero, holm, mean_interval, paired
from physlearn.evaluation.verdicts import fmt, fmt_stats, fmt_tests
from physlearn.methods import BASELINE, method_order

#: The column of the units' own test set: each learner's final test loss from its curve.
TEST_SET_COLUMN = "test set"


def _world_matrices(rows: Sequence[Mapping[str, Any]]) -> dict[str, dict[str, dict[str, float]]]:
    """world -> learner -> column -> loss, seeds averaged."""
    cells: dict[tuple[str, str, str], list[float]] = {}
    for row in rows:
        cells.setdefault((world_key(row["world"]), row["method"], row["column"]), []).append(float(row["loss"]))
    out: dict[str, dict[str, dict[str, float]]] = {}
    for (world, learner, column), losses in cells.items():
        out.setdefault(world, {}).setdefault(learner, {})[column] = float(np.mean(losses))
    return out


def off_diagonal(matrix: Mapping[str, float], plays: Sequence[str], made_by: Sequence[str]) -> float | None:
    """A learner's mean loss over the play columns not made by any of ``made_by`` (``None``: no such column)."""
    others = [matrix[c] for c in plays if c not in made_by and c in matrix]
    return float(np.mean(others)) if others else None


def cross_play_summary(rows: Sequence[Mapping[str, Any]], plays: Sequence[str]) -> dict[str, Any]:
    """The matrix per world and over worlds, each learner's off-diagonal statistic and its paired comparison with
    the baseline (Holm-adjusted over the methods compared), as plain JSON values; ``summary.json``'s ``cross_play``.
    """
    by_world = _world_matrices(rows)
    learners = method_order({row["method"] for row in rows})
    columns = [*plays, TEST_SET_COLUMN]
    worlds = sorted(by_world)
    mean = {
        learner: {
            column: mean_interval(
                [by_world[w][learner][column] for w in worlds if column in by_world[w].get(learner, {})]
            )
            for column in columns
        }
        for learner in learners
    }
    own = {
        learner: {w: off_diagonal(by_world[w][learner], plays, [learner]) for w in worlds if learner in by_world[w]}
        for learner in learners
    }
    versus = {}
    if BASELINE in own:
        for learner in learners:
            if learner == BASELINE:
                continue
            neither = [learner, BASELINE]  # the same columns for both: the plays neither made
            pairs = [
                (
                    off_diagonal(by_world[w][learner], plays, neither),
                    off_diagonal(by_world[w][BASELINE], plays, neither),
                )
                for w in worlds
                if learner in by_world[w] and BASELINE in by_world[w]
            ]
            pairs = [(a, b) for a, b in pairs if a is not None and b is not None]
            versus[learner] = {
                "n": len(pairs),
                "reference": BASELINE,
                "columns": [c for c in plays if c not in neither],
                "off_diagonal": paired([a for a, _ in pairs], [b for _, b in pairs]),
            }
    records = [v["off_diagonal"] for v in versus.values()]
    for record, adjusted in zip(records, holm([r["sign_p"] for r in records])):
        record["holm_p"] = adjusted
    return {
        "learners": learners,
        "plays": list(plays),
        "columns": columns,
        "n_worlds": len(worlds),
        "per_world": [{"world": json.loads(w), "matrix": by_world[w]} for w in worlds],
        "mean": mean,
        "off_diagonal": {
            learner: mean_interval([v for v in own[learner].values() if v is not None]) for learner in learners
        },
        "vs_random": versus,
        "holm": {"family": len(records), "scope": "the cross-play verdict", "level": HOLM_LEVEL},
        "verdict_uses": "each method and the baseline on the same play columns: those neither made (not the test set)",
    }


def cross_play_verdict(summary: Mapping[str, Any]) -> str:
    """One line: each method against the baseline on the plays neither made."""
    parts = []
    for method, versus in summary["vs_random"].items():
        diff = versus["off_diagonal"]["difference"]
        if versus["n"] == 0 or diff["mean"] is None:
            continue
        if diff.get("ci") is None:
            parts.append(f"{method} minus {BASELINE} {fmt(diff['mean'])}")
            continue
        word = ("lower" if diff["mean"] < 0 else "higher") if excludes_zero(diff) else "no evidence of a difference"
        wins = versus["off_diagonal"]["wins"]
        tests = fmt_tests(versus["off_diagonal"])
        parts.append(
            f"{method} minus {BASELINE} {fmt_stats(diff)} ({word}; {wins}/{versus['n']} worlds lower, {tests})"
        )
    if not parts:
        return "Cross-play: no method shares a play column of a third method with the baseline to be compared on."
    return f"Cross-play, each method against {BASELINE} on the plays neither made: " + "; ".join(parts) + "."


def _cell(summary: Mapping[str, Any], learner: str, column: str) -> str:
    value = fmt(summary["mean"][learner][column]["mean"])
    return f"*{value}* (own)" if column == learner else value


def cross_play_section(summary: Mapping[str, Any], how: str) -> str:
    """The report's section: the matrix (rows learners, columns plays and the test set, then the verdict's
    statistic), the verdict line and ``how`` the trials were made."""
    header = ["learner \\ play", *summary["columns"], "other methods' play (mean [95% CI])"]
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    for learner in summary["learners"]:
        cells = [_cell(summary, learner, c) for c in summary["columns"]]
        lines.append("| " + " | ".join([learner, *cells, fmt_stats(summary["off_diagonal"][learner])]) + " |")
    explain = (
        f"Each learner's final predictor on fresh held-out trials of each method's final play in its world ({how}), "
        f"and on the units' own test set ({TEST_SET_COLUMN}: half passive, half scripted-interactor trials). Means "
        f"over {summary['n_worlds']} world(s), each world's seeds averaged first; the diagonal (own) is a learner on "
        "its own method's play; the last column is each learner's mean over the other methods' plays, shown, not "
        "compared (plays differ in difficulty far more than learners do). The verdict compares each method with "
        f"{BASELINE} on the same columns, the plays neither made, paired by world, with sign tests and Holm's "
        f"correction over the {summary['holm']['family']} methods compared."
    )
    return "\n".join(["\n".join(lines), "", f"**{cross_play_verdict(summary)}**", "", explain])
