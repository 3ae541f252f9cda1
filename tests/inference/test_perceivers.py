"""Several perceivers of the same frames (``segments.perceivers``): shared rollouts, each its own perceptual noise,
and the readings their means; the noise's share of a reading's spread shrinks with their number."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

from physlearn.inference.config import SegmentConfig
from physlearn.inference.ideal import posterior_judgement, posterior_mean_latent
from physlearn.judge import run as judge_run
from physlearn.judge.config import JudgeConfig
from physlearn.judge.judging import score
from physlearn.judge.play import play_trial
from physlearn.judge.policies import AgentSpec, build_policy
from physlearn.observer.posterior import entropy_of
from physlearn.world.setups import WorldSetup
from physlearn.world.start_states import sample_start

TRUTH = WorldSetup.parse([3, 0, -3, 0, 0, 3, "B"])
QUESTION = {"kind": "force", "pair": "BD"}


@pytest.fixture(scope="module")
def frames():
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    played = play_trial(
        build_policy(AgentSpec("p", "passive"), 1), [TRUTH], [sample_start(np.random.default_rng(4))], None, 600
    )
    yield played[0]
    torch.set_num_threads(threads)


def _reader(perceivers: int, seed: int = 0):
    config = JudgeConfig()
    config.learner.segments = dataclasses.replace(config.learner.segments, perceivers=perceivers, seed=seed)
    return judge_run.build_learner(config)


def test_the_perceivers_share_the_rollouts_draw_their_own_noise_and_read_as_their_mean(frames):
    one, three = _reader(1), _reader(3)
    for reader in (one, three):
        reader.observe(frames)
    assert np.array_equal(one.sq_error, three.sq_error) and one.frames_scored == three.frames_scored
    each = three.log_probabilities()
    assert each.shape == (3, 3645) and one.log_probabilities().shape == (3645,)
    assert np.allclose(np.exp(each).sum(axis=1), 1.0)
    assert not np.allclose(each[0], each[1])  # each perceiver its own noise draw
    assert np.isclose(three.uncertainty(), np.mean([entropy_of(row) for row in each]))
    assert np.allclose(three.z, np.mean([posterior_mean_latent(row) for row in each], axis=0), atol=1e-6)
    mine = score(three.judgement(), TRUTH, QUESTION)
    theirs = [score(posterior_judgement(row, three.space), TRUTH, QUESTION) for row in each]
    for key in mine:
        assert np.isclose(mine[key], np.mean([t[key] for t in theirs]))
    assert 0.0 <= mine["asked"] <= 1.0 and mine["asked"] in (0.0, 1 / 3, 2 / 3, 1.0)


def test_more_perceivers_shrink_the_noise_draws_spread_of_a_trials_reading(frames):
    """Over 6 noise seeds of one 10 s passive trial, the asked pair's log score varies by the draw alone (0.37
    nats, measured); the mean of 8 perceivers varies less (0.08): about the square root of 8 less."""

    def spread(perceivers: int) -> float:
        readings = []
        for seed in range(6):
            reader = _reader(perceivers, seed)
            reader.observe(frames)
            readings.append(score(reader.judgement(), TRUTH, QUESTION)["asked_log_p"])
        return float(np.std(readings))

    single, crowd = spread(1), spread(8)
    assert single > 0.2 and crowd < 0.5 * single


def test_one_perceiver_is_the_default_and_the_option_is_bounded():
    assert SegmentConfig().perceivers == 1
    with pytest.raises(Exception, match="perceivers"):
        from physlearn.config import load_config

        load_config(JudgeConfig, None, ["learner.segments.perceivers=0"])


def test_the_cached_posterior_is_the_evidences_and_follows_each_observe(frames):
    reader = _reader(2)
    reader.observe(frames[:300])
    sigma = reader.config.sigma
    first = reader.log_probabilities()
    first[:] = 0.0  # a caller's copy: the next reading is not changed by it
    again = reader.log_probabilities()
    assert np.array_equal(again, reader.evidence().log_posterior(sigma)) and not np.array_equal(again, first)
    reader.observe(frames[300:])
    later = reader.log_probabilities()
    assert np.array_equal(later, reader.evidence().log_posterior(sigma)) and not np.array_equal(later, again)
    reader.reset()
    assert np.allclose(reader.log_probabilities(), -np.log(3645))  # back to the prior
