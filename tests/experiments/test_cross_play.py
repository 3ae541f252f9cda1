"""The cross-play test: the matrix's shape, the verdict on the plays a learner did not make, and the trials played."""

from __future__ import annotations

import numpy as np
import pytest

from physlearn.config import load_config
from physlearn.errors import InputError
from physlearn.evaluation.cross_play import TEST_SET_COLUMN, cross_play_section, cross_play_summary
from physlearn.evaluation.curves import Curve
from physlearn.experiments import cross_play
from physlearn.experiments.config import CompareConfig
from physlearn.experiments.cross_play import final_epsilon, play_columns, play_trials
from physlearn.experiments.stages import JobStopped
from physlearn.methods import BASELINE, METHOD_SPECS, METHODS
from physlearn.training.active_config import ActiveConfig
from physlearn.world.layout import CURSOR, HELD

WORLDS = [[0, 3, 0, 3, -3, 0, "B"], [0, 0, 0, 0, 0, 0, "same"], [3, -3, 0, -3, -3, 3, "A"]]


def _rows(loss) -> list[dict]:
    """Rows for every (learner, world, seed 0/1, column) with ``loss(learner, column, world index)``; seed 1 is 0.002
    higher, so averaging seeds is visible."""
    methods = ["separate", "random", "passive", "general"]
    plays = play_columns(methods)
    return [
        {"method": m, "world": w, "seed": s, "column": c, "loss": loss(m, c, k) + 0.002 * s}
        for k, w in enumerate(WORLDS)
        for m in methods
        for s in (0, 1)
        for c in [*plays, TEST_SET_COLUMN]
    ]


def test_the_matrix_has_a_row_per_learner_and_a_column_per_play_and_the_test_set():
    rows = _rows(lambda m, c, k: 0.1 + 0.01 * k)
    summary = cross_play_summary(rows, play_columns(["separate", "random", "passive", "general"]))
    # general plays other worlds: a learner row, no play column
    assert summary["learners"] == ["separate", "random", "passive", "general"]
    assert summary["columns"] == ["separate", "random", "passive", TEST_SET_COLUMN]
    assert set(summary["mean"]) == set(summary["learners"])
    assert all(set(cells) == set(summary["columns"]) for cells in summary["mean"].values())
    assert summary["mean"]["passive"]["random"]["mean"] == pytest.approx(0.111)  # seeds, then worlds, averaged
    assert len(summary["per_world"]) == 3 and summary["n_worlds"] == 3
    table = cross_play_section(summary, "test")
    assert table.count("\n| ") == len(summary["learners"])  # under the header and its rule, a row per learner
    assert "| general | 0.111 | 0.111 | 0.111 | 0.111 |" in table


def test_the_verdict_leaves_out_the_learners_own_play():
    """separate is best on its own play and worst on everyone else's: with its diagonal it would beat random,
    without it it does not."""

    def loss(method, column, k):
        if method == "separate":
            return 0.0 + 0.001 * k if column == "separate" else 0.4 + 0.001 * k
        return 0.3 + 0.001 * k

    rows = _rows(loss)
    plays = play_columns(["separate", "random", "passive", "general"])
    summary = cross_play_summary(rows, plays)
    mean = summary["mean"]
    with_diagonal = {m: np.mean([mean[m][c]["mean"] for c in plays]) for m in ("separate", BASELINE)}
    assert with_diagonal["separate"] < with_diagonal[BASELINE]  # the construction: the diagonal would decide
    versus = summary["vs_random"]["separate"]["off_diagonal"]
    assert versus["difference"]["mean"] == pytest.approx(0.1) and versus["wins"] == 0 and versus["losses"] == 3
    assert versus["difference"]["ci"][0] > 0 and "holm_p" in versus
    assert summary["off_diagonal"]["separate"]["mean"] == pytest.approx(0.402)
    line = cross_play_section(summary, "test").split("**")[1]
    assert "the lowest mean loss is separate's" not in line
    assert "separate minus random 0.1 [" in line and "(higher; 0/3 worlds lower" in line


def test_the_verdict_compares_a_method_and_the_baseline_on_the_same_plays():
    """Every learner scores 0.1 on every play but separate's, which costs every learner 0.9 (a play that holds a
    puck is hard for all). Leaving out only each learner's own column, separate would read 0.1 against random's
    0.5 and win; on the plays neither made (passive's), they are level."""
    rows = _rows(lambda m, c, k: 0.9 if c == "separate" else 0.1)
    summary = cross_play_summary(rows, play_columns(["separate", "random", "passive", "general"]))
    own_only = summary["off_diagonal"]
    assert own_only["separate"]["mean"] < own_only[BASELINE]["mean"] - 0.3  # the biased statistic would decide
    versus = summary["vs_random"]["separate"]
    assert versus["columns"] == ["passive"]
    assert versus["off_diagonal"]["difference"]["mean"] == pytest.approx(0.0, abs=1e-12)
    assert versus["off_diagonal"]["wins"] == 0
    line = cross_play_section(summary, "test").split("**")[1]
    assert "separate minus random" in line and "(lower;" not in line


def test_a_methods_final_epsilon_is_the_one_its_last_frames_of_experience_were_played_with():
    unit = ActiveConfig()
    counters = {"episodes": 40, "epsilon_episodes_offset": 10}
    assert final_epsilon(METHOD_SPECS["separate"], unit, counters) == unit.separate.play_epsilon
    assert final_epsilon(METHOD_SPECS["concurrent"], unit, counters) == unit.rqn.epsilon.value(30)
    assert unit.rqn.epsilon.value(30) != unit.rqn.epsilon.value(40)  # the restart offset counts


def test_play_columns_follow_the_method_table():
    plays = play_columns(METHODS)
    assert plays == [m for m in METHODS if METHOD_SPECS[m].worlds == "own"] and len(plays) == len(METHODS) - 1


def test_trials_are_one_episode_each_of_the_policys_play():
    unit = ActiveConfig(setup=WORLDS[0], seed=3)
    passive = play_trials(unit, "passive", trials=3, frames_per_trial=100)
    played = play_trials(unit, "random", trials=3, frames_per_trial=100)
    assert passive.shape == played.shape == (3, 100, 22)
    assert np.ptp(passive[..., CURSOR], axis=1).max() == 0 and not passive[..., HELD].any()  # the cursor never moves
    assert np.ptp(played[..., CURSOR], axis=1).min() > 0.1  # every random trial moves it
    # the same start states (one seed, one world) played two ways: the pucks start alike, then part
    assert np.array_equal(passive[:, 0, HELD.stop :], played[:, 0, HELD.stop :])
    assert not np.array_equal(passive[:, -1], played[:, -1])
    again = play_trials(ActiveConfig(setup=WORLDS[0], seed=4), "passive", trials=3, frames_per_trial=100)
    assert not np.array_equal(again[:, 0], passive[:, 0])  # another unit seed, other trials


def test_the_stage_resumes_keeps_what_it_made_and_redoes_a_score_of_other_plays(tmp_path, monkeypatch):
    """The stage's files with its play and score stood in for (counted): a stop makes nothing, a re-run makes
    nothing again, a seed added plays only its units and rescores every learner, other settings are refused."""
    made = {"plays": 0, "scores": 0}

    def play(unit, settings):
        made["plays"] += 1
        return np.full((settings.trials, 20, 22), unit.seed, dtype=np.float32)

    def losses(unit, columns):
        made["scores"] += 1
        return {column: float(len(samples)) for column, (samples, _) in columns.items()}

    monkeypatch.setattr(cross_play, "unit_play", play)
    monkeypatch.setattr(cross_play, "column_losses", losses)
    methods = ["random", "passive"]

    def stage(seeds: int, trials: int = 2, stop=None):
        config = load_config(
            CompareConfig, None, [f"run_dir={tmp_path}", f"seeds={seeds}", f"cross_play.trials={trials}"]
        )
        config.methods = methods
        units = [ActiveConfig(method=m, setup=WORLDS[0], seed=s) for s in range(seeds) for m in methods]
        curves = [Curve(u.method, WORLDS[0], u.seed, [0, 10], [1.0, 0.5 + u.seed]) for u in units]
        return cross_play.run_cross_play(config, [WORLDS[0]], units, curves, stop, log=lambda line: None)

    with pytest.raises(JobStopped):
        stage(1, stop=True)
    assert made == {"plays": 0, "scores": 0}
    rows = stage(1)
    assert made == {"plays": 2, "scores": 2} and len(rows) == 2 * 3
    assert {r["column"]: r["loss"] for r in rows if r["method"] == "passive"} == {
        "random": 2 * 15.0,  # 2 trials of 20 frames: 15 windows each
        "passive": 2 * 15.0,
        TEST_SET_COLUMN: 0.5,
    }
    assert stage(1) == rows and made == {"plays": 2, "scores": 2}  # finished: nothing again
    rows = stage(2)  # a seed added: its two plays, and every learner's columns changed
    assert made == {"plays": 4, "scores": 6} and len(rows) == 4 * 3
    assert {r["loss"] for r in rows if r["column"] == "random"} == {4 * 15.0}
    with pytest.raises(InputError, match="cross_play.trials"):
        stage(2, trials=3)
