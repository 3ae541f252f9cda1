"""The judgement run's numbers: each agent's accuracy per reading time over worlds, paired sign tests between
agents at each time with Holm's correction, and the strategy shares beside people's.

The world is the unit of independence (as in :mod:`physlearn.evaluation.statistics`): a world's seeds are averaged
first, intervals are 95% t-intervals over worlds, and two agents are compared on the worlds both played: the mean
difference, how many worlds each is higher in, the two-sided exact sign test, and Holm's correction over every
comparison of the run (all pairs of agents x reading times x the force and mass measures x the readers: the
learner, and the ideal observer on the same frames) as one family.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from physlearn.evaluation.curves import world_key
from physlearn.evaluation.statistics import HOLM_LEVEL, holm, mean_interval, sign_test
from physlearn.observer.strategies import CODES

#: The asked question's score on the trials asked it, as people were scored (each of Bramley et al.'s trials was
#: judged on its own question): measure -> the question kind whose trials it averages, and the reading's score. A
#: question-directed agent plays for the asked question, so these are where its experiments show.
ASKED = {"force_asked": ("force", "asked"), "mass_asked": ("mass", "asked")}
#: The same judgements scored by the log probability of the true answer (``asked_log_p``): it resolves smaller
#: leads than right-or-wrong, as a belief can move toward the truth without its answer flipping.
LOG_SCORES = {"force_asked_log_p": ("force", "asked_log_p"), "mass_asked_log_p": ("mass", "asked_log_p")}
#: Every measure read on the trials of one question kind only.
ON_ASKED_TRIALS = {**ASKED, **LOG_SCORES}
#: The measures compared between agents: the learner's answers to every force and mass question, to the asked one,
#: and the asked one's log score.
COMPARED = ("force", "mass", *ASKED, *LOG_SCORES)
#: Who reads a trial's frames.
READERS = ("learner", "ideal")


def world_means(units: Sequence[Mapping[str, Any]], agent: str, reader: str, measure: str, frame: int) -> dict:
    """world key -> ``reader``'s ``measure`` (a score, or one of :data:`ON_ASKED_TRIALS`) at ``frame`` averaged over
    the world's seeds, for ``agent``."""
    kind, score = ON_ASKED_TRIALS.get(measure, (None, measure))
    by_world: dict[str, list[float]] = {}
    for unit in units:
        if unit["agent"] != agent or reader not in unit["readings"]:
            continue
        if kind is not None and unit["question"]["kind"] != kind:
            continue
        row = next(r for r in unit["readings"][reader] if r["frame"] == frame)
        by_world.setdefault(world_key(unit["world"]), []).append(row[score])
    return {w: float(np.mean(v)) for w, v in by_world.items()}


def accuracy_table(
    units: Sequence[Mapping[str, Any]], agents: Sequence[str], frames: Sequence[int], measures: Sequence[str]
) -> dict[str, Any]:
    """agent -> reader -> measure -> frame -> mean and 95% interval over worlds."""
    table: dict[str, Any] = {}
    for agent in agents:
        table[agent] = {}
        for reader in READERS:
            per = {
                m: {str(f): mean_interval(list(world_means(units, agent, reader, m, f).values())) for f in frames}
                for m in measures
            }
            if any(per[m][str(f)]["n"] for m in measures for f in frames):
                table[agent][reader] = per
    return table


def paired_accuracy(a: Mapping[str, float], b: Mapping[str, float]) -> dict[str, Any]:
    """Agent a against b on the worlds both have: means, the difference, worlds a is higher / tied / lower in, and
    the sign test's p (a higher score is better)."""
    worlds = sorted(set(a) & set(b))
    diffs = np.array([a[w] - b[w] for w in worlds])
    higher, lower = int(np.sum(diffs > 0)), int(np.sum(diffs < 0))
    return {
        "n": len(worlds),
        "a": mean_interval([a[w] for w in worlds]),
        "b": mean_interval([b[w] for w in worlds]),
        "difference": mean_interval(diffs),
        "higher": higher,
        "ties": len(worlds) - higher - lower,
        "lower": lower,
        "sign_p": sign_test(higher, lower),
    }


def pairwise_tests(units: Sequence[Mapping[str, Any]], agents: Sequence[str], frames: Sequence[int]) -> dict[str, Any]:
    """Every pair of agents at every reading time on each compared measure, for each reader that read the trials
    (the learner; the ideal observer where it ran), Holm-corrected as one family."""
    readers = [r for r in READERS if any(r in u["readings"] for u in units)]
    tests = []
    for reader in readers:
        for frame in frames:
            for measure in COMPARED:
                for a, b in itertools.combinations(agents, 2):
                    record = paired_accuracy(
                        world_means(units, a, reader, measure, frame), world_means(units, b, reader, measure, frame)
                    )
                    tests.append(
                        {"reader": reader, "frame": int(frame), "measure": measure, "agent_a": a, "agent_b": b} | record
                    )
    for record, adjusted in zip(tests, holm([t["sign_p"] for t in tests])):
        record["holm_p"] = adjusted
    return {"tests": tests, "holm": {"family": len(tests), "level": HOLM_LEVEL}}


def strategy_shares(units: Sequence[Mapping[str, Any]], agents: Sequence[str]) -> dict[str, Any]:
    """Per agent: its control periods' codes (:mod:`physlearn.observer.strategies`) as shares, and periods a trial."""
    out = {}
    for agent in agents:
        mine = [u for u in units if u["agent"] == agent]
        codes = [c for u in mine for c in u["strategies"]]
        out[agent] = {
            "trials": len(mine),
            "control_periods": len(codes),
            "per_trial": len(codes) / len(mine) if mine else 0.0,
            "share": {code: (codes.count(code) / len(codes) if codes else 0.0) for code in CODES},
        }
    return out


def against_baselines(
    tests: Mapping[str, Any], agents: Sequence[str], baselines: Sequence[str], frame: int
) -> dict[str, Any]:
    """The verdict's own family: each of ``agents`` against each baseline (random, passive) at ``frame``, on every
    :data:`COMPARED` measure, the learner's, oriented so that ``difference`` > 0 and ``higher`` count for the agent;
    Holm's correction over these comparisons alone (``holm_p``) beside the run-wide one (``holm_p_all``)."""
    chosen = []
    for agent in agents:
        for baseline in baselines:
            for measure in COMPARED:
                t = next(
                    t
                    for t in tests["tests"]
                    if (t["reader"], t["frame"], t["measure"]) == ("learner", frame, measure)
                    and {t["agent_a"], t["agent_b"]} == {agent, baseline}
                )
                mine = t["agent_a"] == agent
                chosen.append(
                    {
                        "agent": agent,
                        "baseline": baseline,
                        "measure": measure,
                        "frame": int(frame),
                        "difference": (1 if mine else -1) * t["difference"]["mean"] + 0.0,
                        "higher": t["higher"] if mine else t["lower"],
                        "ties": t["ties"],
                        "lower": t["lower"] if mine else t["higher"],
                        "sign_p": t["sign_p"],
                        "holm_p_all": t["holm_p"],
                    }
                )
    for record, adjusted in zip(chosen, holm([t["sign_p"] for t in chosen])):
        record["holm_p"] = adjusted
        record["beats"] = record["difference"] > 0 and adjusted <= HOLM_LEVEL
    return {"tests": chosen, "holm": {"family": len(chosen), "level": HOLM_LEVEL}}
