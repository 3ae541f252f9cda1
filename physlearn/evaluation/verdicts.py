"""The comparison's numbers in words: formatted figures and plain-English verdict sentences.

The sentences say what the paired comparisons of :func:`physlearn.evaluation.statistics.summarise` show, whichever
way they go: a difference whose 95% interval excludes 0 is named as better or worse, one whose interval includes 0
as no evidence of a difference, and too few units as too few to tell. Each win count carries its sign test and, where
the report has applied it, Holm's adjusted p-value.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from physlearn.evaluation.statistics import excludes_zero
from physlearn.methods import BASELINE


def fmt(value: float | None, digits: int = 4) -> str:
    """A number to ``digits`` significant digits; ``None`` as "n/a".

    Frame counts up to a billion are written out (``35530``, not ``3.553e+04``): they are read
    as counts, and the exponent form hides their size.
    """
    if value is None:
        return "n/a"
    rounded = float(f"{value:.{digits}g}")
    if 10**digits <= abs(rounded) < 1e9:
        return str(int(rounded))
    return f"{rounded:.{digits}g}"


def fmt_stats(stats: Mapping[str, Any]) -> str:
    """``mean [lo, hi]``, or just the mean when there is no interval."""
    if stats.get("ci") is None:
        return f"{fmt(stats.get('mean'))} (no interval, n={stats.get('n', 0)})"
    lo, hi = stats["ci"]
    return f"{fmt(stats['mean'])} [{fmt(lo)}, {fmt(hi)}]"


def fmt_tests(paired: Mapping[str, Any]) -> str:
    """``sign test p=..., Holm p=...`` of a paired comparison (Holm only where the family is known)."""
    text = f"sign test p={fmt(paired['sign_p'], 3)}"
    if "holm_p" in paired:
        text += f", Holm p={fmt(paired['holm_p'], 3)}"
    return text


def _difference_clause(method: str, diff: Mapping[str, Any], lower_means: str, reference: str = BASELINE) -> str:
    if diff.get("ci") is None:
        return f"the difference {fmt(diff.get('mean'))} has no interval (n={diff['n']}): too few units to tell"
    if not excludes_zero(diff):
        return f"the difference {fmt_stats(diff)} includes 0: no evidence of a difference"
    if diff["mean"] < 0:
        return f"the difference {fmt_stats(diff)} excludes 0: {lower_means} with {method} than with {reference}"
    return f"the difference {fmt_stats(diff)} excludes 0: {method} is worse than {reference}"


def _paired_line(
    method: str, label: str, paired: Mapping[str, Any], n: int, lower_means: str, reference: str = BASELINE
) -> str:
    return (
        f"{method}: {label} {fmt_stats(paired['method'])} vs {reference} {fmt_stats(paired['random'])}: "
        f"lower in {paired['wins']}/{n} worlds ({fmt_tests(paired)}); "
        f"{_difference_clause(method, paired['difference'], lower_means, reference)}."
    )


def _reach_line(method: str, reach: Mapping[str, Any], x_unit: str = "frames") -> str:
    median = "median: not reached" if reach["median"] is None else f"median {fmt(reach['median'])} {x_unit}"
    return f"{method}: reached the halfway target in {reach['reached']}/{reach['n']} worlds ({median})."


def verdict_lines(summary: Mapping[str, Any]) -> list[str]:
    """Plain-English sentences saying what the numbers show, whichever way they go.

    Per method other than random: the paired final-loss and AUC comparisons (AUC, the mean loss over training, is
    the "learns faster" measure) and how often it reached the halfway target; then, where the ``general`` arm ran, each
    method's final loss against it (the gain beyond generic learning).
    """
    if not summary["vs_random"]:
        return [f'No "{BASELINE}" curves, so no method can be compared with the random learner.']
    lines = []
    span = f"frames {fmt(summary['frames'][0])}-{fmt(summary['frames'][1])}"
    for method, versus in summary["vs_random"].items():
        if versus["n"] == 0:
            lines.append(f"{method}: no (world, seed) unit in common with {BASELINE}; nothing to compare.")
            continue
        lines.append(_paired_line(method, "final loss", versus["final_loss"], versus["n"], "the predictor ends lower"))
        auc_label = f"mean loss over {span} (AUC)"
        lines.append(_paired_line(method, auc_label, versus["auc"], versus["n"], "the predictor learns faster"))
        lines.append(
            _reach_line(method, summary["per_method"][method]["frames_to_reach"], summary.get("x_unit", "frames"))
        )
    for method, versus in summary.get("vs_general", {}).items():
        if versus["n"]:
            lines.append(
                _paired_line(
                    method,
                    "final loss (its gain beyond generic learning)",
                    versus["final_loss"],
                    versus["n"],
                    "the predictor ends lower",
                    versus["reference"],
                )
            )
    return lines
