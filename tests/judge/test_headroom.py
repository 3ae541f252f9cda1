"""The judge's headroom family: the scripted experiments against the baselines, in the summary and the report."""

from __future__ import annotations

import json

import numpy as np
from _judge_reader import read_with

from physlearn.config import load_config
from physlearn.inference.base import LOG_SCORE_FLOOR, WorldJudgement
from physlearn.judge import run as judge_run
from physlearn.judge.comparisons import COMPARED
from physlearn.judge.config import JudgeConfig
from physlearn.models.world_latent import setup_latent
from physlearn.world.layout import HELD
from physlearn.world.setups import WorldSetup


class RightIfItActed:
    """Answers the truth about a trial in which a puck was held, and a wrong setup about one that was only watched."""

    def reset(self):
        self.acted = False

    def observe(self, frames):
        self.acted |= bool((np.asarray(frames)[:, HELD] > 0.5).any())

    def judgement(self):
        wrong = WorldSetup.parse([-3, -3, -3, -3, -3, -3, "A"] if self.truth.strengths[0] == 3 else [3] * 6 + ["A"])
        return WorldJudgement.from_latent(setup_latent(self.truth if self.acted else wrong))

    def uncertainty(self):
        return 0.0


def _judged(tmp_path, monkeypatch, seeds: int, agents: str):
    """A tiny judge run of ``agents`` on 2 worlds (5 s trials) read by :class:`RightIfItActed`: its report and
    summary."""
    read_with(monkeypatch, RightIfItActed())
    config = load_config(
        JudgeConfig,
        None,
        [
            f"run_dir={tmp_path / 'run'}",
            "worlds=2",
            f"seeds={seeds}",
            "trial_frames=300",
            "times=[5]",
            f"agents={agents}",
            "ideal_observer=false",
            "parallel=1",
        ],
    )
    report = judge_run.judge(config, progress=False, log=lambda line: None)
    return report, json.loads((report.parent / "summary.json").read_text())


def test_the_scripted_experiments_are_judged_against_the_baselines_as_their_own_family(tmp_path, monkeypatch):
    report, summary = _judged(tmp_path, monkeypatch, 2, "[{name: still, kind: passive}, {name: enc, kind: encroach}]")
    assert summary["against_baselines"]["tests"] == []  # no trained experimenter here
    rows = {t["measure"]: t for t in summary["headroom"]["tests"]}
    assert set(rows) == set(COMPARED) and all(t["agent"] == "enc" and t["baseline"] == "still" for t in rows.values())
    # it grabbed in every trial, so it is right where passive is wrong: higher in both worlds (paired by world)
    assert rows["force"]["higher"] == 2 and rows["force"]["difference"] > 0
    # each world had one force trial and one mass trial (2 seeds): the asked measures read each kind's own trial
    assert rows["force_asked"]["higher"] == rows["mass_asked"]["higher"] == 2
    # and their log scores: sure and right (0) against sure and wrong (the floor, log 1e-4)
    assert rows["force_asked_log_p"]["higher"] == rows["mass_asked_log_p"]["higher"] == 2
    assert abs(rows["force_asked_log_p"]["difference"] + np.log(LOG_SCORE_FLOOR)) < 1e-9
    assert "Headroom: each scripted experiment" in report.read_text()


def test_random_skills_is_a_baseline_of_both_families(tmp_path, monkeypatch):
    """A skills experimenter's random start is a baseline beside passive and random play, for the scripted too."""
    agents = "[{name: still, kind: passive}, {name: rs, kind: random_skills}, {name: enc, kind: encroach}]"
    report, summary = _judged(tmp_path, monkeypatch, 1, agents)
    assert {t["baseline"] for t in summary["headroom"]["tests"]} == {"still", "rs"}
    assert {t["agent"] for t in summary["headroom"]["tests"]} == {"enc"}
    assert summary["headroom"]["holm"]["family"] == 2 * len(COMPARED)
    assert "against still and rs (the learner's readings" in report.read_text()
