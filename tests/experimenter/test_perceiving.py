"""The perceiving learner (``learner.method: segments``): the experimenter's and the judge's learner through
people's perceptual noise. Its posterior is a distribution, it learns from watching but stays short of the
noise-free learner on the same frames, and identification progress pays nothing for frames that add no evidence
(no segment scored and no collision read).

The noise-free learner's momentum balance does not apply (it reads exact velocity changes); the perceiving learner
reads collisions and held pucks through its noise instead: tests/inference/test_perceived_experiments.py.
"""

import dataclasses

import numpy as np
import pytest
import torch

from physlearn.config import config_from_dict
from physlearn.envs.episodes import EpisodeBatch
from physlearn.experimenter.learner import LearnerConfig, load_learner
from physlearn.experimenter.rewards import IdentificationProgress
from physlearn.inference.config import PERCEIVING_SIGMA
from physlearn.inference.segments import SegmentObserver
from physlearn.world.cursor import Action
from physlearn.world.setups import WorldSetup
from physlearn.world.start_states import StartState

#: Every puck feels a force: the noise-free learner names this world from a few actions of watching.
ALL_FORCES = WorldSetup.parse([3, -3, 3, -3, 3, -3, "B"])
START = StartState(
    pos=np.array([[1.0, 1.0], [5.0, 1.0], [1.0, 3.0], [5.0, 3.0]]),
    vel=np.array([[0.5, 0.2], [-0.3, 0.4], [0.2, -0.5], [0, 0]]),
)
#: 60 actions (300 frames, 5 s). C comes to rest against a wall within them; the others move on.
ACTIONS = 60


@pytest.fixture(scope="module")
def watched():
    """The world watched for ACTIONS actions: the perceiving learner's rewards, the evidence it has read after each
    action (frames scored and collisions read), its inference, and the noise-free learner's on the same frames."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    perceiving = load_learner(LearnerConfig(method="segments")).inference()
    noise_free = load_learner(LearnerConfig()).inference()
    episode = EpisodeBatch(1, max_actions=None)
    opening = episode.begin([ALL_FORCES], [START])[0]
    for inference in (perceiving, noise_free):
        inference.observe(opening)
    signal = IdentificationProgress(1)
    signal.begin(0, perceiving, ALL_FORCES, None)
    prior = perceiving.uncertainty(), perceiving.judgement().score(ALL_FORCES)
    rewards, scored = [], []
    for _ in range(ACTIONS):
        frames = episode.step(np.array([int(Action.NONE)])).obs[0].copy()
        rewards.append(signal.reward(0, perceiving, frames))
        scored.append((perceiving.frames_scored, perceiving.collisions_read))
        noise_free.observe(frames)
    yield prior, np.array(rewards), np.array(scored), perceiving, noise_free
    torch.set_num_threads(threads)


def test_the_perceiving_learner_is_segments_at_the_calibrated_noise_and_survives_a_checkpoints_config():
    config = config_from_dict(LearnerConfig, dataclasses.asdict(LearnerConfig(method="segments")))
    inference = load_learner(config).inference()
    assert isinstance(inference, SegmentObserver)
    assert inference.config.sigma == PERCEIVING_SIGMA == 0.8
    assert inference.config.collisions and inference.config.held and inference.config.contacts  # all it reads
    assert not isinstance(load_learner(LearnerConfig()).inference(), SegmentObserver)


def test_the_perceiving_posterior_learns_from_watching_but_stays_short_of_the_noise_free_learner(watched):
    (prior_entropy, _), rewards, _, perceiving, noise_free = watched
    p = np.exp(perceiving.log_probabilities())
    assert abs(p.sum() - 1.0) < 1e-9 and (p >= 0).all()
    # The same frames: the noise-free learner is sure; through 0.8 m of noise most of the prior's doubt remains.
    assert noise_free.uncertainty() < 0.2
    assert 1.0 < perceiving.uncertainty() < prior_entropy - 0.2  # measured 8.20 -> 7.85 nats
    assert rewards.sum() == pytest.approx(prior_entropy - perceiving.uncertainty())


def test_identification_progress_pays_nothing_for_frames_that_add_no_evidence(watched):
    _, rewards, scored, _, _ = watched
    frames, collisions = (np.diff(np.concatenate([[0], column])) > 0 for column in scored.T)
    new = frames | collisions
    assert 3 <= new.sum() < ACTIONS // 2  # a reward every segment (30 frames) or collision read, and none between
    assert np.all(rewards[~new] == 0.0)
    # C at rest against a wall no longer hides the other pucks: segments go on through the last quarter
    assert frames[-ACTIONS // 4 :].any()
    assert rewards[new].sum() > 0.2  # measured 0.35 nats at 0.8 m
