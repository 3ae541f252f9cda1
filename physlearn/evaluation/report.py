"""The report of a comparison run: ``report.md`` with its plots, the same report as one self-contained
``report.html``, and ``summary.json``.

:func:`write_report` is what the comparison calls once every unit has run to its budget (the run directory
``runs/<name>/`` holds plots, videos and ``report.md``; see ``docs/architecture.md``). The report is written for a
reader who starts at the top and stops when they know enough: the main figure, a verdict of one line per method,
one table with the columns that decide (each method's final loss and AUC and their paired differences with random,
95% intervals from :func:`physlearn.evaluation.statistics.summarise`), then the detail (the other measures, the full
statistics table with sign tests, the oracle, the other plots, the video, notes) and what was run with its config
last. When there are too few worlds for intervals it says so once. ``summary.json`` holds the same numbers unrounded
for anything that wants to read them back. Every file is written atomically and ``report.md`` last, so bad curves
(found by :func:`summarise` before anything is written) leave an earlier report untouched, and a report never links a
plot that was not written.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import yaml

from physlearn.atomic import write_text
from physlearn.evaluation.curves import MEASURES, Curve, world_key
from physlearn.evaluation.figures import plot_learning_curves, plot_per_world, plot_versus_baseline
from physlearn.evaluation.html import write_html
from physlearn.evaluation.identification_report import identification_summary
from physlearn.evaluation.knowledge import knowledge_sections, knowledge_statistics, knowledge_summary
from physlearn.evaluation.statistics import GENERAL, apply_holm, summarise
from physlearn.evaluation.verdicts import fmt, fmt_stats, too_few_note, verdict_lines
from physlearn.methods import BASELINE, METHOD_SPECS
from physlearn.viz.plots import X_UNITS


def table_header(x_unit: str = "frames") -> tuple[str, ...]:
    """The results table's columns; ``x_unit`` is what the curves' x axis counts (frames, or epochs)."""
    return (
        "method",
        "n",
        "final loss mean [95% CI]",
        "AUC mean [95% CI]",
        f"{x_unit} to reach the halfway target (median; reached)",
        *_VERSUS_HEADER,
    )


_VERSUS_HEADER = (
    f"final loss minus {BASELINE} [95% CI]",
    f"AUC minus {BASELINE} [95% CI]",
    f"worlds lower than {BASELINE} (final / AUC; sign test p, Holm p)",
    f"final loss minus {GENERAL} [95% CI] (gain beyond generic learning)",
)


def _x_unit(summary: Mapping[str, Any]) -> str:
    return summary.get("x_unit", "frames")


# --------------------------------------------------------------------------------------------
# Sections
# --------------------------------------------------------------------------------------------


def _config_block(config: Mapping[str, Any]) -> str:
    """The config as YAML; a JSON round trip first turns tuples, paths and the like into plain values."""
    plain = json.loads(json.dumps(config, default=str))
    return "```yaml\n" + yaml.safe_dump(plain, sort_keys=False, default_flow_style=None).rstrip() + "\n```"


def _scale_line(summary: Mapping[str, Any]) -> str:
    """What was run, in one line under the title."""
    first, last = summary["frames"]
    worlds, seeds = summary["n_worlds"], len(summary["seeds"])
    return (
        f"{len(summary['methods'])} methods ({', '.join(summary['methods'])}) in {worlds} held-out "
        f"world{'s' if worlds != 1 else ''} x {seeds} seed{'s' if seeds != 1 else ''}, from {fmt(first)} to "
        f"{fmt(last)} {X_UNITS[_x_unit(summary)]}; what was run and the config are at the end."
    )


def _what_was_run(summary: Mapping[str, Any], config: Mapping[str, Any]) -> str:
    worlds = "\n".join(f"  - `{json.dumps(w)}`" for w in summary["worlds"])
    first, last = summary["frames"]
    lines = [
        f"- methods: {', '.join(summary['methods'])}",
        f"- worlds ({len(summary['worlds'])}):\n{worlds}",
        f"- seeds: {', '.join(str(s) for s in summary['seeds'])}",
        f"- units (world x seed): {summary['n_units']}",
        f"- span: {fmt(first)} to {fmt(last)} {X_UNITS[_x_unit(summary)]} (the span the AUC averages over)",
    ]
    return "## What was run\n\n" + "\n".join(lines) + "\n\nThe config:\n\n" + _config_block(config)


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def _reach_cell(reach: Mapping[str, Any]) -> str:
    median = "not reached" if reach["median"] is None else fmt(reach["median"])
    return f"{median}; {reach['reached']}/{reach['n']}"


def _versus_cells(method: str, summary: Mapping[str, Any]) -> list[str]:
    """The paired columns: blank for random itself, n/a when there is no random to pair with."""
    general = summary.get("vs_general", {}).get(method)
    general_cell = "(control)" if method == GENERAL else "n/a" if general is None else _general_cell(general)
    if method == BASELINE:
        return ["(baseline)", "(baseline)", "-", general_cell]
    versus = summary["vs_random"].get(method)
    if versus is None:
        return ["n/a", "n/a", "n/a", general_cell]
    final, area = versus["final_loss"], versus["auc"]
    wins = f"{final['wins']}/{versus['n']} / {area['wins']}/{versus['n']} ({_p_cell(final)}; {_p_cell(area)})"
    return [fmt_stats(final["difference"]), fmt_stats(area["difference"]), wins, general_cell]


def _p_cell(paired: Mapping[str, Any]) -> str:
    holm = f", {fmt(paired['holm_p'], 3)}" if "holm_p" in paired else ""
    return f"{fmt(paired['sign_p'], 3)}{holm}"


def _general_cell(versus: Mapping[str, Any]) -> str:
    final = versus["final_loss"]
    return f"{fmt_stats(final['difference'])}; {final['wins']}/{versus['n']} lower ({_p_cell(final)})"


def _table_row(method: str, summary: Mapping[str, Any]) -> str:
    stats = summary["per_method"][method]
    cells = [
        method,
        str(stats["n"]),
        fmt_stats(stats["final_loss"]),
        fmt_stats(stats["auc"]),
        _reach_cell(stats["frames_to_reach"]),
        *_versus_cells(method, summary),
    ]
    return "| " + " | ".join(_cell(c) for c in cells) + " |"


def decision_header(value: str = "final loss") -> tuple[str, ...]:
    """The columns that decide: each method's own final ``value`` and AUC, their paired differences with random, and
    in how many worlds it was lower."""
    return ("method", "n", value, f"minus {BASELINE}", "AUC", f"minus {BASELINE}", f"worlds lower than {BASELINE}")


def _decision_row(method: str, summary: Mapping[str, Any]) -> list[str]:
    stats = summary["per_method"][method]
    versus = summary["vs_random"].get(method)
    if method == BASELINE:
        paired = ["(baseline)", "(baseline)", "-"]
    elif versus is None:
        paired = ["n/a", "n/a", "n/a"]
    else:
        final, area = versus["final_loss"], versus["auc"]
        wins = f"{final['wins']}/{versus['n']} / {area['wins']}/{versus['n']}"
        paired = [fmt_stats(final["difference"]), fmt_stats(area["difference"]), wins]
    own = [fmt_stats(stats["final_loss"]), fmt_stats(stats["auc"])]
    return [method, str(stats["n"]), own[0], paired[0], own[1], paired[1], paired[2]]


def decision_table(summary: Mapping[str, Any], value: str = "final loss") -> str:
    """The markdown table a reader decides by: one row per method, the columns of :func:`decision_header`."""
    return _markdown_table(decision_header(value), [_decision_row(m, summary) for m in summary["methods"]])


def results_table(summary: Mapping[str, Any]) -> str:
    """The full markdown table: one row per method, paired columns against random with sign tests, frames to
    reach and the gain beyond the general arm."""
    columns = table_header(_x_unit(summary))
    header = "| " + " | ".join(columns) + " |"
    rule = "|" + "|".join("---" for _ in columns) + "|"
    rows = [_table_row(method, summary) for method in summary["methods"]]
    return "\n".join([header, rule, *rows])


def _results(summary: Mapping[str, Any]) -> str:
    """The decision table and how to read it; the report's warnings under it."""
    explain = (
        f"Test loss of the world predictor on the held-out world's test trials: final is at the end of the budget, "
        f"AUC the mean over the whole {_x_unit(summary)[:-1]} span (lower is better, and a lower AUC is faster "
        f"learning). minus {BASELINE}: paired by world, negative is better; worlds lower: by final loss / by AUC. "
        "Means over worlds [95% interval]."
    )
    warnings = "".join(f"\n\n> Note: {w}" for w in summary["warnings"])
    return "## Results\n\n" + decision_table(summary) + "\n\n" + explain + warnings


def _detail(summary: Mapping[str, Any]) -> str:
    """The full test-loss table and every definition behind it."""
    holm = summary.get("holm", {})
    family = f"{holm.get('family', 0)} sign tests ({holm.get('scope', 'this table')})"
    unit = _x_unit(summary)
    explain = (
        f"Intervals: {summary['interval']}; n is the number of worlds. AUC is the mean test loss over "
        f"the {unit[:-1]} span (normalised area under the curve). Differences are paired by world (seeds "
        f"averaged first): method minus {BASELINE}, so negative is better; a win is a world where the method is "
        f"lower. Each win count has its two-sided exact sign test (ties left out); Holm's correction at level "
        f"{holm.get('level', 0.05):g} over the family of {family} adjusts those p-values. "
        f"{unit.capitalize()} to reach: {unit} {summary['reach_target']}; a world counts as reached when all its "
        f"seeds reached it. The {GENERAL} column (where that arm ran) is method minus the {GENERAL} control arm, "
        "which continued the same predictor on as many fresh frames of other, random worlds: what is left is "
        "world-specific learning."
    )
    return "## Test loss in detail\n\n" + results_table(summary) + "\n\n" + explain


def _verdict(summary: Mapping[str, Any]) -> str:
    note = too_few_note(summary)
    lines = "\n".join(f"- {line}" for line in verdict_lines(summary))
    return "## Verdict\n\n" + (f"> {note}\n\n" if note else "") + lines


def _make_plots(
    out_dir: Path, curves: Sequence[Curve], methods: Sequence[str], title: str, x_unit: str
) -> list[tuple[str, str]]:
    """Draw the report's figures into ``out_dir``; returns (caption, file name) pairs."""
    xlabel = X_UNITS[x_unit]
    figures = [
        (
            f"Test loss vs {xlabel}, all methods (mean and 95% band over worlds)",
            plot_learning_curves(curves, out_dir / "curves.png", title=title, xlabel=xlabel),
        )
    ]
    for method in methods:
        figure = METHOD_SPECS[method].figure if method in METHOD_SPECS else None
        if figure is not None and BASELINE in methods:
            path = plot_versus_baseline(curves, method, out_dir / figure.file, xlabel=xlabel)
            figures.append((figure.caption, path))
    figures.append(("Per world", plot_per_world(curves, out_dir / "per_world.png")))
    return [(caption, path.name) for caption, path in figures]


def _figure(caption: str, name: str) -> str:
    return f"![{caption}]({name})"


def _plots_section(figures: Sequence[tuple[str, str]]) -> str:
    return "## Other plots\n\n" + "\n\n".join(_figure(caption, name) for caption, name in figures)


def _video_section(out_dir: Path, video: str | Path) -> str:
    """A link to the video, relative to the report when it sits under ``out_dir``."""
    target = Path(video)
    try:
        target = target.resolve().relative_to(Path(out_dir).resolve())
    except ValueError:
        pass  # outside the report's directory: keep the path as given
    return f"## Video\n\n[Episode video]({target.as_posix()})"


def _notes_section(notes: Sequence[str]) -> str:
    return "## Notes\n\n" + "\n".join(f"- {note}" for note in notes)


# --------------------------------------------------------------------------------------------
# Entry point
# --------------------------------------------------------------------------------------------


def write_report(
    out_dir: str | Path,
    curves: Sequence[Curve],
    *,
    title: str,
    config: Mapping[str, Any],
    notes: Sequence[str] = (),
    video: str | Path | None = None,
    extra_sections: Sequence[tuple[str, str]] = (),
    x_unit: str = "frames",
) -> Path:
    """Write ``report.md``, ``report.html``, ``summary.json`` and the plots into ``out_dir``; returns the report path.

    Beside the test loss, every optional measure that all curves carry (:data:`MEASURES`: free-flight and contact
    loss, rollout errors) gets the same table and verdict (``summary.json``'s ``measures``), and the oracle row
    (our simulator with the true setup) is shown per world. Holm's correction covers the sign tests of every table.
    ``extra_sections`` are (heading, markdown body) pairs appended before the notes, for whatever
    the runner wants to add (timings, a catch-rate table, ...). ``video`` is linked, not copied:
    an absolute path under ``out_dir`` becomes relative to the report, anything else is used as
    given (so a relative path should be relative to ``out_dir``). ``x_unit`` (a key of
    :data:`~physlearn.viz.plots.X_UNITS`) is what the curves' x axis counts: frames of experience, or epochs of
    continued training (Figure 6.3's protocol); tables, verdicts and axes name it.
    """
    out_dir = Path(out_dir)
    os.makedirs(out_dir, exist_ok=True)
    curves = list(curves)
    summary = summarise(curves)
    knowledge = knowledge_statistics(curves)  # the ideal observer's columns, where the curves have them
    summary.update(knowledge_summary(curves, knowledge))
    measures = measure_summaries(curves)
    apply_holm([summary, *measures.values(), *knowledge.values()], "every table of this report")
    for table in (summary, *measures.values()):
        table["x_unit"] = x_unit
    summary["measures"] = measures
    summary["oracle"] = oracle_rows(curves)
    figures = _make_plots(out_dir, curves, summary["methods"], title, x_unit)
    write_text(out_dir / "summary.json", json.dumps(summary, indent=2) + "\n")
    (main_caption, main_figure), *other_figures = figures
    sections = [
        f"# {title}",
        _scale_line(summary),
        _figure(main_caption, main_figure),
        _verdict(summary),
        _results(summary),
    ]
    sections.extend(_measure_section(name, measure) for name, measure in measures.items())
    sections.append(_detail(summary))
    if summary["oracle"]:
        sections.append(_oracle_section(summary["oracle"], summary))
    if other_figures:
        sections.append(_plots_section(other_figures))
    sections.extend(knowledge_sections(out_dir, curves, summary))
    if video is not None:
        sections.append(_video_section(out_dir, video))
    sections.extend(f"## {heading}\n\n{body.strip()}" for heading, body in extra_sections)
    if notes:
        sections.append(_notes_section(notes))
    sections.append(_what_was_run(summary, config))
    markdown = "\n\n".join(sections) + "\n"
    write_html(out_dir / "report.html", markdown, title)
    return write_text(out_dir / "report.md", markdown)


# --------------------------------------------------------------------------------------------
# The measures beside the test loss
# --------------------------------------------------------------------------------------------

#: What each measure is, for its section of the report.
MEASURE_DOCS = {
    "free_flight_loss": (
        "Free-flight loss",
        "Loss on the test windows with no puck within 5 cm of touching another puck or a wall, nothing held, and no "
        "frame-to-frame velocity change above 0.5 m/s in any puck over the window's 6 frames (the jump test catches "
        "bounces inside a frame that the distance margin misses). Only damping and the hidden pair forces act there, "
        "but over one frame they change the loss by about 4e-5: this loss measures kinematics more than forces.",
    ),
    "contact_loss": (
        "Contact-window loss",
        "Loss on the test windows with a puck-puck contact: two puck centres within 2 x 0.25 + 0.01 m of each other "
        "in any of the window's 6 frames (5 inputs and the target). Collisions are where the heavy puck's mass shows.",
    ),
    **{
        f"rollout_error_m/{h}": (
            f"Open-loop rollout error at {h} frames (m)",
            f"Mean distance between predicted and true puck centres {h} frames into an open-loop rollout from 5 true "
            "frames (cursor and held columns from the data), over the world's held-out test trials: where forces and "
            "masses add up.",
        )
        for h in ("30", "60", "120")
    },
}


def measure_summaries(curves: Sequence[Curve]) -> dict[str, dict[str, Any]]:
    """The test-loss statistics of :func:`summarise` for each measure that every curve carries."""
    out = {}
    for name in MEASURES:
        measured = [c.measure(name) for c in curves]
        if measured and all(m is not None for m in measured):
            out[name] = summarise(measured)
    return out


def _measure_section(name: str, summary: Mapping[str, Any]) -> str:
    """A measure beside the test loss: what it is, and the decision table over it."""
    heading, doc = MEASURE_DOCS.get(name, (name, ""))
    return "\n".join([f"## {heading}", "", doc, "", decision_table(summary, "final")])


def oracle_rows(curves: Sequence[Curve]) -> list[dict[str, Any]]:
    """Per world: the oracle's numbers (the same in every unit of the world) beside the mean start and best final
    value of each measure, so a reader sees how much is left to learn."""
    rows: dict[str, dict[str, Any]] = {}
    for curve in curves:
        if curve.oracle:
            rows.setdefault(world_key(curve.world), {"world": curve.world, "oracle": curve.oracle})
    return list(rows.values())


def _oracle_value(oracle: Mapping[str, Any], name: str) -> float | None:
    if name.startswith("rollout_error_m/"):
        return (oracle.get("rollout_error_m") or {}).get(name.split("/", 1)[1])
    return oracle.get(name)


def _oracle_section(rows: Sequence[Mapping[str, Any]], summary: Mapping[str, Any]) -> str:
    names = ["test_loss", *summary["measures"]]
    header = "| world | " + " | ".join(f"oracle {n}" for n in names) + " |"
    rule = "|" + "|".join("---" for _ in range(len(names) + 1)) + "|"
    body = [
        f"| `{world_key(r['world'])}` | " + " | ".join(fmt(_oracle_value(r["oracle"], n)) for n in names) + " |"
        for r in rows
    ]
    explain = (
        "Our own simulator with the world's true setup, started from each test window's last input state (spin "
        "unknown, taken as 0; cursor and held puck from the data), scored on the same windows and rollouts as the "
        "predictors. The gap between a method's final value and this row is what is left to learn."
    )
    return "\n".join(["## Oracle: the simulator with the true setup", "", explain, "", header, rule, *body])


# --------------------------------------------------------------------------------------------
# Sections the comparison adds
# --------------------------------------------------------------------------------------------


def relative_section(out_dir: str | Path, curves: Sequence[Curve], name: str, title: str) -> str:
    """A plot of each curve divided by its own first point (:meth:`Curve.relative`), and why; returns markdown."""
    plot_learning_curves([c.relative() for c in curves], Path(out_dir) / name, title=title)
    return (
        "Every method starts from the same pre-trained predictor in each world; dividing by that starting loss "
        "removes the differences between worlds; mean and 95% band over worlds, each world's seeds averaged first."
        f"\n\n![relative learning curves]({name})"
    )


# --------------------------------------------------------------------------------------------
# What the agents did: RQN training, intrinsic reward per loop, behaviour (issue 9, items 1-2)
# --------------------------------------------------------------------------------------------

#: The behaviour table's columns: (heading, key of :meth:`physlearn.envs.behaviour.BehaviourCounts.rates`).
BEHAVIOUR_COLUMNS = (
    ("grabs / 1000 frames", "grabs_per_1000"),
    ("releases > 2 m/s / 1000", "fast_releases_per_1000"),
    ("puck-puck contacts / 1000", "puck_contacts_per_1000"),
    ("puck-wall contacts / 1000", "wall_contacts_per_1000"),
    ("fraction of frames holding", "holding_fraction"),
    ("mean puck speed (m/s)", "mean_puck_speed"),
)


def _mean_of(rows: Sequence[Mapping[str, Any]], key: str) -> float | None:
    values = [float(r[key]) for r in rows if r.get(key) is not None]
    return sum(values) / len(values) if values else None


def _markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    return "\n".join([*lines, *("| " + " | ".join(_cell(c) for c in row) + " |" for row in rows)])


def behaviour_section(units: Mapping[str, Sequence[Mapping[str, Any]]]) -> str | None:
    """The behaviour table (methods as rows, means over each method's units) from the units' summaries; None when
    no unit recorded its behaviour."""
    rows = []
    for method, summaries in units.items():
        behaviour = [s["behaviour"] for s in summaries if s.get("behaviour")]
        if behaviour:
            frames = sum(int(b["frames"]) for b in behaviour)
            means = [fmt(_mean_of(behaviour, key)) for _, key in BEHAVIOUR_COLUMNS]
            rows.append([method, str(len(behaviour)), fmt(frames), *means])
    if not rows:
        return None
    header = ["method", "units", "frames counted", *(heading for heading, _ in BEHAVIOUR_COLUMNS)]
    return "\n".join(
        [
            "What each method's player did in the frames the predictor learnt from (the separate framework's "
            "agent-training frames are not counted), measured by `physlearn/envs/behaviour.py`: a grab is a held flag "
            "going 0 to 1; a fast release a held flag going 1 to 0 with the puck then faster than 2 m/s; a contact "
            "the onset of two centres within 2 r + 0.02 m (puck-puck) or a centre within r + 0.02 m of a wall face. "
            "Rates are per 1,000 frames, means over the method's units.",
            "",
            _markdown_table(header, rows),
        ]
    )


def agent_training_section(units: Mapping[str, Sequence[Mapping[str, Any]]]) -> str | None:
    """How much each method's RQN trained (updates, target copies, actions of agent training, per unit), and the
    intrinsic reward per loop of the separate framework's agent phases; None when no method's agent plays."""
    rows = []
    loops: dict[str, dict[int, list[Mapping[str, Any]]]] = {}
    for method, summaries in units.items():
        counted = [s for s in summaries if "rqn_updates" in s]
        if counted and any(s.get("agent_actions") or s.get("rqn_updates") for s in counted):
            updates = [int(s["rqn_updates"]) for s in counted]
            copies = [int(s["target_copies"]) for s in counted]
            actions = [int(s["agent_actions"]) for s in counted]
            rows.append(
                [
                    method,
                    str(len(counted)),
                    f"{fmt(min(actions))} - {fmt(max(actions))}",
                    f"{fmt(min(updates))} - {fmt(max(updates))}",
                    fmt(min(u / a if a else 0.0 for u, a in zip(updates, actions))),
                    f"{min(copies)} - {max(copies)}",
                ]
            )
        for summary in summaries:
            for record in summary.get("intrinsic_by_loop") or []:
                loops.setdefault(method, {}).setdefault(int(record["loop"]), []).append(record)
    if not rows:
        return None
    parts = [
        "Per unit, the RQN's training (ranges over the method's units): actions of agent training (all worlds; the "
        "separate framework's agent phases, the whole run for the concurrent one), RQN updates (batch of the "
        "config's `agent.batch_size`), the fewest updates per action of any unit, and target-network copies.",
        "",
        _markdown_table(
            ["method", "units", "agent actions", "RQN updates", "updates per action (min)", "target copies"], rows
        ),
    ]
    for method, by_loop in loops.items():
        loop_rows = [
            [
                str(k),
                str(len(records)),
                fmt(_mean_of(records, "rqn_updates")),
                fmt(_mean_of(records, "return_before")),
                fmt(_mean_of(records, "return_after")),
                fmt(_mean_of(records, "return_rise")),
                f"{sum(1 for r in records if (r.get('return_rise') or 0) > 0)}/{len(records)}",
                fmt(_mean_of(records, "start")),
                fmt(_mean_of(records, "end")),
            ]
            for k, records in sorted(by_loop.items())
        ]
        header = [
            "loop",
            "units",
            "RQN updates",
            "return before",
            "return after",
            "rise",
            "units rising",
            "reward/action, first quarter",
            "last quarter",
        ]
        parts += [
            "",
            f"{method}, per loop: the agent's intrinsic return (the frozen predictor's weighted loss times lambda_r, "
            "summed over `separate.probe_actions` actions, mean over `separate.probe_worlds` worlds of the unit's "
            "setup, the same start states before and after, epsilon `separate.play_epsilon`) before and after the "
            "loop's agent phase; and the intrinsic reward per action during the phase itself (with exploration, over "
            "its first and last quarter of chunks). Means over units.",
            "",
            _markdown_table(header, loop_rows),
        ]
    return "\n".join(parts)


def add_unit_records(
    out_dir: str | Path, units: Mapping[str, Sequence[Mapping[str, Any]]], extra: Mapping[str, Any] | None = None
) -> None:
    """Add each method's per-unit RQN counts, intrinsic reward per loop and behaviour to ``summary.json``, per
    method the world identification where the units measured it, and the runner's ``extra`` keys (the cross-play
    matrix)."""
    path = Path(out_dir) / "summary.json"
    summary = json.loads(path.read_text())
    keys = ("unit", "rqn_updates", "target_copies", "agent_actions", "behaviour", "intrinsic_by_loop")
    summary["units"] = {method: [{k: s.get(k) for k in keys} for s in rows] for method, rows in units.items()}
    identification = identification_summary(units)  # conditioned predictors only
    if identification:
        summary["identification"] = identification
    summary.update(extra or {})
    write_text(path, json.dumps(summary, indent=2) + "\n")
