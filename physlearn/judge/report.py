"""The judgement run's report: ``report.md`` with ``judgements.png``, and ``summary.json``.

Laid out as the comparison's (:mod:`physlearn.evaluation.report`): the figure first, then the tables that decide
(accuracy at each reading time per agent, learner and ideal observer; the asked and the other question beside
people's active and yoked lines; the paired sign tests with Holm's correction), the strategies beside people's,
notes, and the config last. Every file is written atomically and ``report.md`` last, so a report never links a
plot that was not written.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from matplotlib.figure import Figure

from physlearn.agents.experiments import EXPERIMENTS
from physlearn.atomic import write_text
from physlearn.config import config_to_dict
from physlearn.evaluation.curves import world_key
from physlearn.judge.comparisons import (
    ASKED,
    LOG_SCORES,
    ON_ASKED_TRIALS,
    accuracy_table,
    against_baselines,
    pairwise_tests,
    strategy_shares,
)
from physlearn.judge.judging import SCORES
from physlearn.judge.pretraining import training_notes
from physlearn.observer.strategies import CODES, people
from physlearn.world.constants import FPS, TRIAL_FRAMES

FIGURE = "judgements.png"
#: The agents every experimenter (and scripted experiment) is tested against: watching, random actions, and random
#: skills (what a skills experimenter plays before it learns).
BASELINE_KINDS = ("random", "random_skills", "passive")
#: People's conditions, and how their lines are drawn.
#: How the headroom family is introduced: scripted experiments, no training, the instrument's check.
HEADROOM_WHO = "Headroom: each scripted experiment (no training; can any play beat watching with this learner?)"
PEOPLE_STYLES = {"passive": "--", "active": ":", "yoked": "-."}
#: The report's measure names -> people's question.
QUESTIONS = {"force": "force", "mass": "mass"}
#: The figure's lower row: the asked question's log score on each kind's trials, and its panel titles.
LOG_SCORE_PANELS = {
    "force_asked_log_p": "force trials: log p of the asked pair's true answer",
    "mass_asked_log_p": "mass trials: log p of the true heavy puck",
}
#: The uniform prior's log score on each kind's asked question (three answers a pair, five for the heavy puck).
PRIOR_LOG_SCORE = {"force_asked_log_p": -np.log(3.0), "mass_asked_log_p": -np.log(5.0)}


def _fmt(stats: Mapping[str, Any]) -> str:
    if not stats.get("n"):
        return "n/a"
    ci = stats.get("ci")
    return f"{stats['mean']:.2f}" + (f" [{ci[0]:.2f}, {ci[1]:.2f}]" if ci else "")


def _p(value: float) -> str:
    return f"{value:.3g}"


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return "\n".join([*lines, *("| " + " | ".join(row) + " |" for row in rows)])


def plot_judgements(table: Mapping[str, Any], frames: Sequence[int], reference: Mapping[str, Any], path: Path) -> Path:
    """Top: force and mass accuracy against seconds per agent (learner: solid with its 95% band over worlds; ideal
    observer: dashed), people's passive, active and yoked lines (after one 1,800-frame trial). Bottom: the learner's
    log score of the asked question on each kind's trials, with the prior's."""
    fig = Figure(figsize=(12, 8), layout="constrained")
    axes = fig.subplots(2, 2)
    colours = [f"C{k % 10}" for k in range(len(table))]
    for ax, (measure, question) in zip(axes[0], QUESTIONS.items(), strict=True):
        _plot_measure(ax, table, measure, frames, colours)
        for condition, style in PEOPLE_STYLES.items():
            ax.axhline(reference[question][condition], color="black", ls=style, lw=1, label=f"people, {condition}")
        ax.axvline(TRIAL_FRAMES / FPS, color="grey", lw=0.6)
        ax.set_xlabel(f"seconds of world time ({FPS} frames a second)")
        ax.set_ylabel(f"{question} judgements right (share)")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
    axes[0, 0].set_title("force: the six pair questions")
    axes[0, 1].set_title("mass: the heavy puck (or none)")
    for ax, (measure, title) in zip(axes[1], LOG_SCORE_PANELS.items(), strict=True):
        _plot_measure(ax, table, measure, frames, colours, ideal=False)
        ax.axhline(PRIOR_LOG_SCORE[measure], color="black", ls="--", lw=1, label="the prior")
        ax.set_title(title)
        ax.set_xlabel(f"seconds of world time ({FPS} frames a second)")
        ax.set_ylabel("log probability of the true answer (nats)")
        ax.grid(alpha=0.3)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=7, loc="outside right center")
    fig.savefig(path, dpi=80)
    return path


def _plot_measure(ax, table: Mapping[str, Any], measure: str, frames: Sequence[int], colours, ideal: bool = True):
    """Each agent's ``measure`` against seconds: the learner solid with its 95% band over worlds, the ideal observer
    dashed (where it read, and ``ideal``)."""
    seconds = [f / FPS for f in frames]
    for colour, (agent, readers) in zip(colours, table.items()):
        learner = [readers["learner"][measure][str(f)] for f in frames]
        ax.plot(seconds, [s["mean"] for s in learner], marker="o", color=colour, label=f"{agent}: learner")
        if all(s["ci"] for s in learner):
            ax.fill_between(
                seconds, [s["ci"][0] for s in learner], [s["ci"][1] for s in learner], color=colour, alpha=0.12
            )
        if ideal and "ideal" in readers:
            means = [readers["ideal"][measure][str(f)]["mean"] for f in frames]
            ax.plot(seconds, means, color=colour, ls="--", lw=1, marker="x", label=f"{agent}: ideal observer")


def _accuracy_section(table: Mapping[str, Any], frames: Sequence[int]) -> str:
    header = ["agent", "reader", "measure", *(f"{f / FPS:g} s" for f in frames)]
    rows = []
    for agent, readers in table.items():
        for reader, measures in readers.items():
            for measure in QUESTIONS:
                rows.append([agent, reader, measure, *(_fmt(measures[measure][str(f)]) for f in frames)])
    return (
        "Share of judgements right, mean and 95% t-interval over worlds (each world's seeds averaged first). "
        "force: the six pair questions of the trial; mass: the heavy puck, or none.\n\n" + _table(header, rows)
    )


def _questions_section(table: Mapping[str, Any], frames: Sequence[int], reference: Mapping[str, Any]) -> str:
    last = str(frames[-1])
    rows = [
        [agent, *(_fmt(readers["learner"][m][last]) for m in (*ASKED, *LOG_SCORES, "other"))]
        for agent, readers in table.items()
    ]
    rows.append(
        [
            "people, active / yoked",
            *(f"{reference[kind]['active']:.2f} / {reference[kind]['yoked']:.2f}" for kind, _ in ASKED.values()),
            *("" for _ in LOG_SCORES),
            "",
        ]
    )
    rows.append(["the uniform prior", "", "", *(f"{PRIOR_LOG_SCORE[m]:.2f}" for m in LOG_SCORES), ""])
    return (
        f"At {frames[-1] / FPS:g} s, the learner on each trial's own question, as people were scored: the asked pair "
        "on the force trials (force_asked), the heavy puck on the mass trials (mass_asked); a question-directed agent "
        "played for it. The log scores are the log probability (nats) the learner gives the asked question's true "
        "answer (higher is better; 0 is sure and right): they see a belief move toward the truth before its answer "
        "flips. The other question is a yoked viewer of the same frames asked what the agent was not (force "
        "and mass trials mixed). People's active players knew their question; yoked viewers were asked the other.\n\n"
        + _table(
            [
                "agent",
                "force question (asked)",
                "mass question (asked)",
                "force asked, log p",
                "mass asked, log p",
                "other question (yoked)",
            ],
            rows,
        )
    )


def _verdict(table: Mapping[str, Any], tests: Mapping[str, Any], frames: Sequence[int]) -> str:
    """One line per reader at the last time: each agent's force / mass, and the comparisons Holm keeps."""
    last = frames[-1]
    lines = []
    for reader in ("learner", "ideal"):
        at_last = {
            agent: {m: r[reader][m][str(last)]["mean"] for m in QUESTIONS} for agent, r in table.items() if reader in r
        }
        shown = [f"{agent} {v['force']:.2f} / {v['mass']:.2f}" for agent, v in at_last.items()]
        if not shown:
            continue
        kept = [
            f"{t['agent_a']} {'>' if t['difference']['mean'] > 0 else '<'} {t['agent_b']} on {t['measure']} "
            f"(Holm p {_p(t['holm_p'])})"
            for t in tests["tests"]
            if t["reader"] == reader and t["frame"] == last and t["holm_p"] <= tests["holm"]["level"]
        ]
        lines.append(
            f"- **{reader}** at {last / FPS:g} s, force / mass: "
            + "; ".join(shown)
            + ". "
            + ("Holm keeps: " + "; ".join(kept) + "." if kept else "No difference between agents survives Holm.")
        )
    return "\n".join(lines)


def _in_words(names: Sequence[str]) -> str:
    """``a``, ``a and b``, ``a, b and c``."""
    return " and ".join(filter(None, [", ".join(names[:-1]), names[-1] if names else ""]))


def _against_baselines(verdict: Mapping[str, Any], who: str = "Each experimenter") -> str:
    """One line per experimenter: whether it beats every baseline at the last time on every measure, with each
    comparison (oriented for the experimenter) under the verdict family's Holm and the run-wide one."""
    by_agent: dict[str, list] = {}
    for t in verdict["tests"]:
        by_agent.setdefault(t["agent"], []).append(t)
    lines = []
    for agent, rows in by_agent.items():
        beats = all(t["beats"] for t in rows)
        baselines = _in_words(list(dict.fromkeys(t["baseline"] for t in rows)))
        parts = [
            f"{t['measure']} vs {t['baseline']} {t['difference']:+.2f} ({t['higher']} / {t['ties']} / {t['lower']} "
            f"worlds, sign p {_p(t['sign_p'])}, Holm p {_p(t['holm_p'])}, over all {_p(t['holm_p_all'])})"
            for t in rows
        ]
        lines.append(
            f"- **{agent}** {'beats' if beats else 'does not beat'} {baselines} at {rows[0]['frame'] / FPS:g} s on "
            "every measure: " + "; ".join(parts) + "."
        )
    if lines:
        lines.insert(
            0,
            f"{who} against {baselines} (the learner's readings; higher / tied / lower worlds for the "
            f"experimenter; Holm over these {verdict['holm']['family']} comparisons, and over all of the run's):",
        )
    return "\n".join(lines)


def _tests_section(tests: Mapping[str, Any], frames: Sequence[int] | None = None) -> str:
    header = ["reader", "time", "measure", "a vs b", "a - b", "worlds a higher / tied / lower", "sign p", "Holm p"]
    rows = [
        [
            t["reader"],
            f"{t['frame'] / FPS:g} s",
            t["measure"],
            f"{t['agent_a']} vs {t['agent_b']}",
            _fmt(t["difference"]),
            f"{t['higher']} / {t['ties']} / {t['lower']}",
            _p(t["sign_p"]),
            _p(t["holm_p"]) + (" *" if t["holm_p"] <= tests["holm"]["level"] else ""),
        ]
        for t in tests["tests"]
        if frames is None or t["frame"] in frames
    ]
    return (
        f"Accuracy, or for a *_log_p measure the asked answer's log score in nats (the learner's; the ideal observer's "
        f"on the same frames), agent a minus agent b on the worlds both "
        f"played (seeds averaged per world), the "
        f"two-sided exact sign test over worlds, and Holm's correction over all {tests['holm']['family']} comparisons "
        f"(* at family-wise {tests['holm']['level']}).\n\n" + _table(header, rows)
    )


def _strategies_section(shares: Mapping[str, Any]) -> str:
    theirs = people()["control_periods"]
    rows = [
        [agent, str(s["control_periods"]), f"{s['per_trial']:.2f}", *(f"{s['share'][c]:.0%}" for c in CODES)]
        for agent, s in shares.items()
    ]
    for question, key in (("force", "force_question"), ("mass", "mass_question")):
        p = theirs[key]
        rows.append(
            [f"people, {question} question", str(p["total"]), f"{p['per_trial']:.2f}"]
            + [f"{p['share'][c]:.0%}" for c in CODES]
        )
    return (
        "Each agent's control periods (grab to release) coded into Bramley et al.'s categories "
        "(physlearn.observer.strategies), beside people's (Experiment 2, coded by hand).\n\n"
        + _table(["who", "control periods", "per trial", *CODES], rows)
    )


def _notes(config, frames: Sequence[int], worlds: list) -> list[str]:
    notes = [
        f"{len(worlds)} held-out worlds ({', '.join(f'`{world_key(w)}`' for w in worlds[:4])}"
        + (", ..." if len(worlds) > 4 else "")
        + f") x {config.seeds} seeds; one {config.trial_frames}-frame trial per agent, world and seed, from the same "
        "start state for every agent.",
        f"Learner: physlearn.inference method {config.learner.method} ({config.learner.adapt})"
        + (
            f", perceptual noise {config.learner.segments.sigma} m, each trial read by {config.perceivers} "
            "perceiver(s) (own noise draws; scores are their means)"
            if config.learner.method == "segments"
            else ""
        )
        + ", predictor "
        + (f"`{config.predictor}`" if config.predictor else "a fresh conditioned model (its free step only)")
        + f"; ideal observer: sigma {config.ideal.sigma} m, segments of {config.ideal.segment_frames} frames"
        + ("" if config.ideal_observer else " (off in this run)")
        + (
            f", on the first {config.ideal_worlds} world(s) only (every agent and seed)"
            if config.ideal_observer and 0 < config.ideal_worlds < len(worlds)
            else ""
        )
        + ".",
        f"People's lines (Bramley et al. 2018, Experiment 1) are after one 1,800-frame trial ({TRIAL_FRAMES / FPS:g} s "
        f"at {FPS} frames a second).",
    ]
    dropped = [t for t in config.times if round(t * FPS) > config.trial_frames]
    if dropped:
        notes.append(
            f"Times past the trial's end ({config.trial_frames} frames) are left out: "
            + ", ".join(f"{t:g} s" for t in dropped)
            + f" (set trial_frames to {round(max(dropped) * FPS)} to reach them)."
        )
    return notes + training_notes(config)


def write_report(config, worlds: list, units: Sequence[Mapping[str, Any]]) -> Path:
    """summary.json, judgements.png, then report.md in the run directory; returns report.md's path."""
    root = config.root
    agents = [spec.name for spec in config.agents]
    frames = config.read_frames()
    reference = people()["judgement_accuracy_experiment_1"]
    table = accuracy_table(units, agents, frames, (*SCORES, *ON_ASKED_TRIALS))
    tests = pairwise_tests(units, agents, frames)
    shares = strategy_shares(units, agents)
    experimenters = [s.name for s in config.agents if s.kind == "experimenter"]
    baselines = [s.name for s in config.agents if s.kind in BASELINE_KINDS]
    verdict = against_baselines(tests, experimenters, baselines, frames[-1])
    # The scripted experiments' own family: whether any play beats watching with this learner (the headroom).
    scripted = [s.name for s in config.agents if s.kind in EXPERIMENTS]
    headroom = against_baselines(tests, scripted, baselines, frames[-1])
    summary = {
        "agents": agents,
        "worlds": worlds,
        "seeds": config.seeds,
        "frames": frames,
        "seconds": [f / FPS for f in frames],
        "accuracy": table,
        "pairwise": tests,
        "against_baselines": verdict,
        "headroom": headroom,
        "strategies": shares,
        "people": {"judgements": reference, "strategies": people()["control_periods"]},
        "units": list(units),
    }
    write_text(root / "summary.json", json.dumps(summary, indent=1) + "\n")
    plot_judgements(table, frames, reference, root / FIGURE)
    verdict_parts = [
        _verdict(table, tests, frames),
        _against_baselines(verdict),
        _against_baselines(headroom, HEADROOM_WHO),
    ]
    sections = [
        f"# Judgements at people's budget: {config.name}",
        f"![accuracy against time]({FIGURE})\n\nForce and mass accuracy read from the learner's z against seconds of "
        "world time, per agent (solid: the learner, band: 95% over worlds; dashed: the ideal observer on the same "
        "frames; lines that coincide are drawn over one another), people's passive, active and yoked lines (after "
        "one 1,800-frame trial; grey: its end).",
        "## Verdict\n\n" + "\n\n".join(filter(None, verdict_parts)),
        "## Accuracy at each time\n\n" + _accuracy_section(table, frames),
        "## The asked and the other question\n\n" + _questions_section(table, frames, reference),
        f"## Paired sign tests between agents at {frames[-1] / FPS:g} s\n\n" + _tests_section(tests, frames[-1:]),
        "## Strategies\n\n" + _strategies_section(shares),
        "## Paired sign tests at every time\n\n" + _tests_section(tests),
        "## Notes\n\n" + "\n".join(f"- {n}" for n in _notes(config, frames, worlds)),
        "## Config\n\n```yaml\n" + yaml.safe_dump(config_to_dict(config), sort_keys=False) + "```",
    ]
    return write_text(root / "report.md", "\n\n".join(sections) + "\n")
