"""The comparison's numbers in words: formatted figures and plain-English verdict sentences.

The sentences say what the paired comparisons of :func:`physlearn.evaluation.statistics.summarise` show, whichever
way they go: a difference whose 95% interval excludes 0 is named as better or worse, one whose interval includes 0
as no evidence of a difference; with too few worlds for an interval the value stands alone and the report says once
why (:func:`too_few_note`). Each win count carries its sign test and, where the report has applied it, Holm's
adjusted p-value.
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
    """``mean [lo, hi]``, or just the mean when there is no interval (n < 2: the report says so once,
    :func:`too_few_note`, rather than in every cell)."""
    if stats.get("ci") is None:
        return fmt(stats.get("mean"))
    lo, hi = stats["ci"]
    return f"{fmt(stats['mean'])} [{fmt(lo)}, {fmt(hi)}]"


def too_few_note(summary: Mapping[str, Any]) -> str | None:
    """One sentence when some number of ``summary`` has no interval (fewer than 2 worlds); ``None`` otherwise."""
    n = summary.get("n_worlds", 0)
    if n >= 2:
        return None
    return (
        f"With {n} world{'s' if n != 1 else ''}, no 95% interval or sign test can be given: every number in this "
        "report is one world's value, and no difference below is evidence either way (run more worlds for that)."
    )


def fmt_tests(paired: Mapping[str, Any]) -> str:
    """``sign test p=..., Holm p=...`` of a paired comparison (Holm only where the family is known)."""
    text = f"sign test p={fmt(paired['sign_p'], 3)}"
    if "holm_p" in paired:
        text += f", Holm p={fmt(paired['holm_p'], 3)}"
    return text


#: How a verdict names a measure's outcome: (lower with the method, higher with it, no evidence either way).
OUTCOMES = {
    "final loss": (
        "the predictor ends lower with {method} than with {reference}",
        "{method} ends higher than {reference}",
    ),
    "AUC": (
        "the predictor learns faster with {method} than with {reference}",
        "{method} learns slower than {reference}",
    ),
}


def _paired_clause(method: str, label: str, paired: Mapping[str, Any], n: int, reference: str) -> str:
    """What the paired difference of ``label`` says (better, worse, no evidence; the bare value without an
    interval), then the worlds where the method is lower, with the sign test where there is an interval."""
    diff = paired["difference"]
    lower, higher = (text.format(method=method, reference=reference) for text in OUTCOMES[label])
    if diff.get("ci") is None:  # one world: the value alone (the report says once why there is no verdict)
        mean = diff.get("mean") or 0.0
        side = "lower than" if mean < 0 else "higher than" if mean > 0 else "the same as"
        return f"{label} {fmt(abs(mean))} {side} {reference}"
    if not excludes_zero(diff):
        outcome = f"{label}: no evidence of a difference from {reference} (interval includes 0)"
    else:
        outcome = f"{lower if diff['mean'] < 0 else higher} ({label} interval excludes 0)"
    return f"{outcome}, lower in {paired['wins']}/{n} worlds ({fmt_tests(paired)})"


def verdict_lines(summary: Mapping[str, Any]) -> list[str]:
    """The verdict, one line per method: its final loss and AUC (the mean loss over training: the "learns faster"
    measure) against random, each with what its interval says, whichever way it goes; then, where the ``general``
    arm ran, each method's final loss against it (the gain beyond generic learning). The table beside it has the
    values; a line says what they mean.
    """
    if not summary["vs_random"]:
        return [f'No "{BASELINE}" curves, so no method can be compared with the random learner.']
    lines = []
    for method, versus in summary["vs_random"].items():
        n = versus["n"]
        if n == 0:
            lines.append(f"{method}: no (world, seed) unit in common with {BASELINE}; nothing to compare.")
            continue
        final = _paired_clause(method, "final loss", versus["final_loss"], n, BASELINE)
        auc = _paired_clause(method, "AUC", versus["auc"], n, BASELINE)
        lines.append(f"{method}: {final}; {auc}.")
    for method, versus in summary.get("vs_general", {}).items():
        if versus["n"]:
            gain = _paired_clause(method, "final loss", versus["final_loss"], versus["n"], versus["reference"])
            lines.append(f"{method} (its gain beyond generic learning): {gain}.")
    return lines
