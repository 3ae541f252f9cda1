"""The log score of a judgement: the log probability a reader gives each question's true answer, from its posterior's
marginals (or, for a point estimate, its answers held as sure), floored; and the judge's asked question scored so."""

from __future__ import annotations

import numpy as np
import torch

from physlearn.inference.base import LOG_SCORE_FLOOR, WorldJudgement
from physlearn.inference.ideal import posterior_judgement
from physlearn.judge import run as judge_run
from physlearn.judge.config import JudgeConfig
from physlearn.judge.judging import read_trial, score
from physlearn.judge.play import play_trial
from physlearn.judge.policies import AgentSpec, build_policy
from physlearn.models.world_latent import setup_latent
from physlearn.observer.hypotheses import full_space, setup_codes
from physlearn.world.setups import PAIR_NAMES, WorldSetup
from physlearn.world.start_states import sample_start

TRUTH = WorldSetup.parse([3, 0, -3, 0, 0, 3, "B"])


def test_the_log_score_sees_a_belief_move_toward_the_truth_before_its_answer_flips():
    forces, heavy = np.full((6, 3), 1 / 3), np.full(5, 0.2)
    true_force, true_heavy = setup_codes(TRUTH)
    before, after = forces.copy(), forces.copy()
    wrong = (true_force[0] + 1) % 3
    before[0] = 0.0
    before[0, wrong], before[0, true_force[0]], before[0, (wrong + 1) % 3] = 0.6, 0.2, 0.2
    after[0] = 0.0
    after[0, wrong], after[0, true_force[0]], after[0, (wrong + 1) % 3] = 0.5, 0.45, 0.05
    codes = np.where(np.arange(6) == 0, wrong, true_force)
    reads = [WorldJudgement(codes, true_heavy, f, heavy) for f in (before, after)]
    assert [r.score(TRUTH)[0] for r in reads] == [5 / 6, 5 / 6]  # pair AB wrong both times: accuracy is blind
    (pairs_before, heavy_before), (pairs_after, _) = (r.log_scores(TRUTH) for r in reads)
    assert np.isclose(pairs_before[0], np.log(0.2)) and np.isclose(pairs_after[0], np.log(0.45))
    assert np.allclose(pairs_before[1:], np.log(1 / 3)) and np.isclose(heavy_before, np.log(0.2))


def test_a_point_estimate_is_sure_of_its_answers_and_a_sure_wrong_answer_scores_the_floor():
    right = WorldJudgement.from_latent(setup_latent(TRUTH))
    pairs, heavy = right.log_scores(TRUTH)
    assert (pairs == 0.0).all() and heavy == 0.0
    other = WorldSetup.parse([-3, 0, 3, 0, 0, -3, "C"])
    pairs, heavy = WorldJudgement.from_latent(setup_latent(other)).log_scores(TRUTH)
    floor = np.log(LOG_SCORE_FLOOR)
    assert np.allclose(pairs, [floor, 0, floor, 0, 0, floor]) and heavy == floor


def test_a_posterior_judgement_carries_its_marginals_and_the_prior_scores_one_in_three_and_one_in_five():
    space = full_space()
    uniform = np.full(len(space), -np.log(len(space)))
    judged = posterior_judgement(uniform, space)
    pairs, heavy = judged.log_scores(TRUTH)
    assert np.allclose(pairs, np.log(1 / 3)) and np.isclose(heavy, np.log(1 / 5))
    sure = np.full(len(space), -np.inf)
    sure[space.index(TRUTH)] = 0.0
    pairs, heavy = posterior_judgement(sure, space).log_scores(TRUTH)
    assert np.allclose(pairs, 0.0) and np.isclose(heavy, 0.0)
    scores = score(posterior_judgement(uniform, space), TRUTH, {"kind": "force", "pair": PAIR_NAMES[2]})
    assert np.isclose(scores["asked_log_p"], np.log(1 / 3))
    assert np.isclose(score(judged, TRUTH, {"kind": "mass"})["asked_log_p"], np.log(1 / 5))


def test_the_judges_learner_gains_log_score_on_the_asked_pair_by_watching_a_world_whose_pair_attracts():
    """The perceiving learner, watching 20 s of a world: its belief in AB's true answer (attract) rises from the
    prior's third; the score is read at each reading time like the other scores."""
    torch.manual_seed(0)
    learner = judge_run.build_learner(JudgeConfig())
    starts = [sample_start(np.random.default_rng(3))]
    frames = play_trial(build_policy(AgentSpec("p", "passive"), 0), [TRUTH], starts, None, 1200)[0]
    rows = read_trial(learner, frames, TRUTH, {"kind": "force", "pair": "AB"}, [1, 1200])
    assert np.isclose(rows[0]["asked_log_p"], np.log(1 / 3), atol=0.05)
    assert rows[-1]["asked_log_p"] > np.log(1 / 3) + 0.3
