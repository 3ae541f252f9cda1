"""What each method's play revealed to the ideal observer, and how it played: the report's knowledge and strategies.

A unit's curve may carry knowledge columns (:mod:`physlearn.training.knowledge`: the observer's posterior
entropy, probability of the true setup, force and mass accuracy on the unit's followed worlds) and a
``strategies`` tally (Bramley et al.'s codes of its control periods). This module summarises them with the
loss's statistics (:mod:`physlearn.evaluation.statistics`: seeds averaged within a world, the final value's mean
and 95% t-interval over worlds, the paired difference against random with its sign test, the mean over the frame
span), draws the force
and mass accuracy curves with people's passive and active accuracies as reference lines, and tallies each
method's control periods beside people's shares for the force and the mass questions.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from matplotlib.figure import Figure

from physlearn.evaluation.curves import KNOWLEDGE_KEYS, Curve
from physlearn.evaluation.figures import method_curves
from physlearn.evaluation.statistics import common_grid, comparisons, summarise
from physlearn.evaluation.verdicts import fmt, fmt_stats, fmt_tests
from physlearn.methods import BASELINE, method_order
from physlearn.observer.strategies import CODES, people
from physlearn.viz.plots import FRAMES_LABEL, _draw, _save

#: How each column reads, and which way is better.
COLUMN_LABELS = {
    "entropy": "posterior entropy (nats; lower: knows more)",
    "p_true": "p(true setup) (higher: knows more)",
    "force_accuracy": "pair forces right (share of 6; higher: knows more)",
    "mass_accuracy": "heavy puck right (share; higher: knows more)",
}
#: People's question for each accuracy column (Bramley et al. 2018, experiment 1).
PEOPLE_QUESTION = {"force_accuracy": "force", "mass_accuracy": "mass"}


def knowledge_curves(curves: Sequence[Curve], column: str) -> list[Curve]:
    """Each curve with ``column`` in place of its loss; empty unless every curve has the column."""
    chosen = [c.measure(column) for c in curves]
    return [c for c in chosen if c is not None] if all(c is not None for c in chosen) else []


#: Columns where a higher value means the observer knows more (for entropy, lower does): a win is a world where the
#: method is higher.
HIGHER_IS_BETTER = ("p_true", "force_accuracy", "mass_accuracy")


def knowledge_statistics(curves: Sequence[Curve]) -> dict[str, dict[str, Any]]:
    """Per knowledge column, the loss's own summary (:func:`~physlearn.evaluation.statistics.summarise`) of the
    column: seeds averaged within a world, 95% t-intervals over worlds, paired differences against random with
    sign tests. Wins and losses are swapped for the columns where higher is better, so a win always means the
    method's play revealed more. The report adds these comparisons to its Holm family."""
    out = {}
    for column in KNOWLEDGE_KEYS:
        chosen = knowledge_curves(curves, column)
        if not chosen:
            continue
        summary = summarise(chosen)
        if column in HIGHER_IS_BETTER:
            for record in comparisons(summary):
                record["wins"], record["losses"] = record["losses"], record["wins"]
        out[column] = summary
    return out


def knowledge_summary(curves: Sequence[Curve], statistics: Mapping[str, Mapping[str, Any]] | None = None) -> dict:
    """``{"knowledge": column -> method -> {final, mean_over_span, vs_random}, "strategies": ...}`` from
    :func:`knowledge_statistics` (pass them to share their records, e.g. their Holm p-values); empty keys are left
    out (curves without the columns give ``{}``)."""
    statistics = knowledge_statistics(curves) if statistics is None else statistics
    out: dict[str, Any] = {}
    columns = {}
    for column, summary in statistics.items():
        stats = {}
        for method, per_method in summary["per_method"].items():
            entry = {"final": per_method["final_loss"], "mean_over_span": per_method["auc"]}
            if method in summary.get("vs_random", {}):
                entry["vs_random"] = summary["vs_random"][method]["final_loss"]
            stats[method] = entry
        columns[column] = stats
    if columns:
        out["knowledge"] = columns
    strategies = strategies_summary(curves)
    if strategies:
        out["strategies"] = strategies
    return out


def strategies_summary(curves: Sequence[Curve]) -> dict[str, Any]:
    """Per method, every unit's control periods pooled: shares of each code, periods per trial, counts."""
    out = {}
    for method in method_order(c.method for c in curves):
        tallies = [c.strategies for c in curves if c.method == method and c.strategies]
        if not tallies:
            continue
        counts = {code: sum(round(t["share"][code] * t["control_periods"]) for t in tallies) for code in CODES}
        total, trials = sum(counts.values()), sum(t["trials"] for t in tallies)
        out[method] = {
            "units": len(tallies),
            "trials": trials,
            "control_periods": total,
            "per_trial": total / trials if trials else 0.0,
            "share": {code: counts[code] / total if total else 0.0 for code in CODES},
        }
    return out


def _versus_cell(versus: Mapping[str, Any]) -> str:
    """The paired difference [95% CI], then the worlds where the method's observer knew more (sign test, Holm)."""
    n = versus["wins"] + versus["ties"] + versus["losses"]
    return f"{fmt_stats(versus['difference'])}; more in {versus['wins']}/{n} ({fmt_tests(versus)})"


def knowledge_table(summary: Mapping[str, Any]) -> str:
    """Markdown: per method, each column's final value [95% CI] and its paired difference with random."""
    columns = list(summary["knowledge"])
    header = ["method", *[f"{c} final" for c in columns], *[f"{c} minus {BASELINE}" for c in columns]]
    rows = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    methods = method_order({m for stats in summary["knowledge"].values() for m in stats})
    for method in methods:
        cells = [method]
        cells += [fmt_stats(summary["knowledge"][c][method]["final"]) for c in columns]
        for c in columns:
            versus = summary["knowledge"][c][method].get("vs_random")
            cells.append("(baseline)" if method == BASELINE else _versus_cell(versus) if versus else "n/a")
        rows.append("| " + " | ".join(cells) + " |")
    return "\n".join(rows)


def strategies_table(strategies: Mapping[str, Any]) -> str:
    """Markdown: each method's shares of the codes and control periods per trial, then people's two questions."""
    reference = people()["control_periods"]
    header = ["who", "periods", "per trial", *CODES]
    rows = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    for name, tally in [
        *strategies.items(),
        *((f"people, {q.split('_')[0]} question", t) for q, t in reference.items()),
    ]:
        total = tally.get("control_periods", tally.get("total"))
        shares = [f"{100 * tally['share'].get(code, 0.0):.0f}%" for code in CODES]
        rows.append("| " + " | ".join([name, str(total), fmt(tally["per_trial"], 3), *shares]) + " |")
    return "\n".join(rows)


def plot_accuracy(curves: Sequence[Curve], path: str | Path) -> Path:
    """Force and mass accuracy against frames, per method (mean and 95% band over worlds, each world's seeds
    averaged first, as in the knowledge table), people's passive and active accuracies as dashed and dotted lines."""
    accuracy = people()["judgement_accuracy_experiment_1"]
    fig = Figure(figsize=(11, 4.2), layout="constrained")
    axes = fig.subplots(1, 2)
    for ax, column in zip(axes, ("force_accuracy", "mass_accuracy")):
        chosen = knowledge_curves(curves, column)
        groups = method_curves(chosen, common_grid(chosen), over_worlds=True)
        _draw(ax, groups, [g.method for g in groups])
        question = PEOPLE_QUESTION[column]
        ax.axhline(accuracy[question]["passive"], color="black", linestyle="--", linewidth=1, label="people, passive")
        ax.axhline(accuracy[question]["active"], color="black", linestyle=":", linewidth=1.5, label="people, active")
        ax.set_xlabel(FRAMES_LABEL)
        ax.set_ylabel(COLUMN_LABELS[column])
        ax.set_ylim(0, 1)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle("What the ideal observer learns from each method's play (mean and 95% band over worlds)")
    return _save(fig, path)


def knowledge_sections(out_dir: str | Path, curves: Sequence[Curve], summary: Mapping[str, Any]) -> list[str]:
    """The report's knowledge and strategies sections (markdown, each with its heading); none without the data."""
    sections = []
    if "knowledge" in summary:
        parts = [
            "## Knowledge: what the ideal observer learns from the play",
            "The observer (`physlearn/observer`) watches a sample of each unit's frames of experience "
            "(`knowledge.worlds` world instances, at most `knowledge.max_frames` frames each) and answers the "
            "people's questions: which force acts between each pair, which puck is heavy. Final values with the "
            f"loss's statistics: {summary.get('interval', '95% t-interval over worlds')}; differences are paired "
            f"by world, method minus {BASELINE}; 'more in k/n' counts the worlds where the method's observer knew "
            "more (lower entropy, higher p(true) or accuracy), with the two-sided sign test and Holm's correction "
            "over every table of the report.",
            knowledge_table(summary),
        ]
        if all(column in summary["knowledge"] for column in PEOPLE_QUESTION):
            name = plot_accuracy(curves, Path(out_dir) / "knowledge.png").name
            parts.append(
                "![force and mass accuracy against frames, mean and 95% band over worlds (seeds averaged within a "
                f"world, as in the table), people as reference lines]({name})"
            )
        sections.append("\n\n".join(parts))
    if "strategies" in summary:
        sections.append(
            "\n\n".join(
                [
                    "## Strategies: control periods in Bramley et al.'s categories",
                    "Each control period (grab to release) of the sampled trials coded by "
                    "`physlearn.observer.strategies` (an agent's target pucks: the held puck and the one that comes "
                    "closest to it); people's shares from Bramley et al. (2018, experiment 2).",
                    strategies_table(summary["strategies"]),
                ]
            )
        )
    return sections


__all__ = ["knowledge_sections", "knowledge_statistics", "knowledge_summary", "plot_accuracy", "strategies_summary"]
