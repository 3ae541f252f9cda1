"""The experimenter's rewards about the hidden properties (issue 20's "Done when"): identification progress falls
to zero on frames that add nothing new and is positive on the first collision of unequal masses; a question's
reward ignores progress on another question.

The learner is a fresh conditioned model: its default likelihood (free-motion windows by the free step, collisions
by the momentum balance) uses no network weights, so no pre-training is needed (physlearn.experimenter.learner).
"""

import numpy as np
import pytest
import torch

from physlearn.envs.episodes import EpisodeBatch
from physlearn.errors import InputError
from physlearn.experimenter.learner import LearnerConfig, load_learner
from physlearn.experimenter.questions import QUESTIONS, check_question
from physlearn.experimenter.rewards import GammaProgress, IdentificationProgress, learner_uncertainty
from physlearn.world.cursor import Action
from physlearn.world.setups import WorldSetup
from physlearn.world.start_states import StartState

#: Every puck feels a force, so the free-motion windows show the whole setup within a few actions.
ALL_FORCES = WorldSetup.parse([3, -3, 3, -3, 3, -3, "B"])
#: No forces and A heavy: A's mass shows only when it hits another puck.
NO_FORCES_A_HEAVY = WorldSetup.parse([0, 0, 0, 0, 0, 0, "A"])
#: A rolls into B, at rest in the middle; C and D rest in the far corners.
COLLIDING = StartState(
    pos=np.array([[1.2, 2.0], [3.0, 2.0], [5.2, 0.8], [5.2, 3.2]]), vel=np.array([[2.0, 0.0], [0, 0], [0, 0], [0, 0]])
)
PASSIVE_START = StartState(
    pos=np.array([[1.0, 1.0], [5.0, 1.0], [1.0, 3.0], [5.0, 3.0]]),
    vel=np.array([[0.5, 0.2], [-0.3, 0.4], [0.2, -0.5], [0, 0]]),
)


@pytest.fixture(scope="module")
def learner():
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # batches of 3,645 tiny ops: threads only contend
    yield load_learner(LearnerConfig())
    torch.set_num_threads(threads)


def play_passive(learner, signal, setup, start, actions, question=None):
    """Rewards (actions,) of ``signal`` in one world left alone (the cursor never moves), and its inference."""
    episode = EpisodeBatch(1, max_actions=None)
    inference = learner.inference()
    inference.observe(episode.begin([setup], [start])[0])
    signal.begin(0, inference, setup, question)
    none = np.array([int(Action.NONE)])
    rewards = [signal.reward(0, inference, episode.step(none).obs[0].copy()) for _ in range(actions)]
    return np.array(rewards), inference


def first_collision_action(inference) -> int:
    """The action whose frames hold the first collision the learner weighed."""
    from physlearn.inference.collisions import collision_steps

    frames = inference.history.frames
    (t, *_), *_ = collision_steps(frames, inference.history.held_so_far)
    return (t - 5) // 5  # the opening's 5 frames come first, then 5 an action


def test_identification_progress_falls_to_zero_once_the_world_is_known(learner):
    rewards, inference = play_passive(learner, IdentificationProgress(1), ALL_FORCES, PASSIVE_START, 60)
    assert rewards[:10].sum() > 5.0  # most of the 8.2 nats of the prior go in the first actions
    assert inference.uncertainty() < 0.2
    assert inference.judgement().score(ALL_FORCES) == (1.0, True)
    assert np.abs(rewards[-10:]).max() < 1e-3


def test_identification_progress_pays_the_first_collision_of_unequal_masses(learner):
    rewards, inference = play_passive(learner, IdentificationProgress(1), NO_FORCES_A_HEAVY, COLLIDING, 20)
    hit = first_collision_action(inference)
    assert 0 < hit < 15
    # The mass question holds ln 5 = 1.6 nats before the hit (free motion without forces shows no mass); the
    # free motion before it pays only the slow drop of the pair forces' last doubts (0.3-0.7 nats an action).
    assert rewards[hit] > 1.0
    assert rewards[hit] > 2 * rewards[max(hit - 3, 0) : hit].max()
    assert inference.judgement().score(NO_FORCES_A_HEAVY) == (1.0, True)


def test_a_question_directed_reward_ignores_the_other_question(learner):
    mass, inference = play_passive(learner, IdentificationProgress(1), NO_FORCES_A_HEAVY, COLLIDING, 20, "mass")
    force, _ = play_passive(learner, IdentificationProgress(1), NO_FORCES_A_HEAVY, COLLIDING, 20, "force:AB")
    hit = first_collision_action(inference)
    assert mass[hit] > 0.5
    assert abs(force[hit]) < 1e-6  # the collision shows masses only
    assert force[:5].sum() > 0.5  # the pair's no-force answer was learnt from the free motion before
    assert learner_uncertainty(inference, "mass") < 0.01


def test_gamma_progress_fades_as_z_settles_and_is_blind_to_masses_without_forces(learner):
    undirected, _ = play_passive(learner, GammaProgress(1, learner, gamma=0.5), ALL_FORCES, PASSIVE_START, 50)
    assert undirected[:10].max() > 0
    assert np.abs(undirected[-20:]).max() < 1e-9
    # Without forces a mass changes no free-motion prediction: the loss, so gamma-progress, cannot see it.
    masses, _ = play_passive(learner, GammaProgress(1, learner, 0.5), NO_FORCES_A_HEAVY, COLLIDING, 12, "mass")
    assert np.abs(masses).max() < 1e-12


def test_questions_are_checked():
    assert check_question("force:CD") == "force:CD" and len(QUESTIONS) == 7
    with pytest.raises(InputError, match="not a question"):
        check_question("force:AE")
