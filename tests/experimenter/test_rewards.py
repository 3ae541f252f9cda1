"""The experimenter's rewards about the hidden properties (issue 20's "Done when"): identification progress falls
to zero on frames that add nothing new and is positive on the first collision of unequal masses; a question's
reward ignores progress on another question. The dissertation's loss over z pays a noisy TV for ever, where its
loss drop, like every progress reward, falls to zero once a world left alone is known.

The learner is a fresh conditioned model: its default likelihood (free-motion windows by the free step, collisions
by the momentum balance) uses no network weights, so no pre-training is needed (physlearn.experimenter.learner).
"""

import numpy as np
import pytest
import torch

from physlearn.cli.main import main
from physlearn.envs.episodes import EpisodeBatch
from physlearn.errors import InputError
from physlearn.experimenter.learner import LearnerConfig, load_learner
from physlearn.experimenter.noisy_tv import NoisyTVConfig, install
from physlearn.experimenter.questions import QUESTIONS, check_question
from physlearn.experimenter.rewards import (
    GammaProgress,
    IdentificationProgress,
    PredictionLoss,
    RewardConfig,
    build_reward,
    learner_uncertainty,
)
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
#: Only C and D attract; they start near each other, A and B apart in the lower corners.
CD_ONLY = WorldSetup.parse([0, 0, 0, 0, 0, 3, "A"])
CD_CLOSE = StartState(
    pos=np.array([[0.8, 0.8], [5.2, 0.8], [2.5, 2.8], [3.5, 2.8]]),
    vel=np.array([[0.3, 0.2], [-0.3, 0.2], [0, 0], [0, 0]]),
)
#: Puck A kicked every frame (the noisy-TV control's default impulse).
NOISY_A = NoisyTVConfig(puck=0)


@pytest.fixture(scope="module")
def learner():
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # batches of 3,645 tiny ops: threads only contend
    yield load_learner(LearnerConfig())
    torch.set_num_threads(threads)


def play_passive(learner, signal, setup, start, actions, question=None, noisy_tv=NoisyTVConfig()):
    """Rewards (actions,) of ``signal`` in one world left alone (the cursor never moves), and its inference."""
    episode = EpisodeBatch(1, max_actions=None)
    install(episode, noisy_tv)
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


def loss_kind(learner, kind):
    return build_reward(RewardConfig(kind=kind), 1, learner)


def test_the_loss_pays_a_noisy_tv_for_ever_and_the_loss_drop_does_not_pay_a_known_world(learner):
    kicked, inference = play_passive(learner, loss_kind(learner, "loss"), ALL_FORCES, PASSIVE_START, 30, None, NOISY_A)
    still, _ = play_passive(learner, loss_kind(learner, "loss"), ALL_FORCES, PASSIVE_START, 30)
    # The same world, start and (no) actions: the kicks the free step cannot predict cost 1e-2 a window (measured
    # 0.012-0.11), the known world 1.4e-5 at the first action and 1e-9 at the last.
    assert (kicked > 100 * still).all() and kicked[-10:].min() > 1e5 * still[-10:].max()
    # z has converged (the learner is sure, wrongly: nothing explains the kicks), and the loss does not fall.
    assert learner_uncertainty(inference, None) < 0.1
    assert kicked[-10:].mean() > 0.5 * kicked[:10].mean()
    assert still[-10:].max() < 1e-3 * still[0]  # the world without kicks is learnt: its loss falls
    drop, inference = play_passive(learner, loss_kind(learner, "loss_drop"), ALL_FORCES, PASSIVE_START, 30)
    assert drop[0] > 0 and inference.judgement().score(ALL_FORCES) == (1.0, True)
    assert np.abs(drop[-10:]).max() < 1e-3 * drop[0]
    # The loss drop is the loss minus the loss after the update: never more than the loss.
    assert (drop <= still + 1e-12).all()


def test_the_question_directed_loss_drop_ignores_progress_on_the_other_question(learner):
    drops = {
        question: play_passive(learner, loss_kind(learner, "loss_drop"), CD_ONLY, CD_CLOSE, 12, question)[0]
        for question in (None, "force:CD", "force:AB")
    }
    assert drops["force:CD"].sum() > 0.9 * drops[None].sum() > 0  # measured equal: CD's force is all there is
    assert np.abs(drops["force:AB"]).max() < 1e-3 * drops["force:CD"].sum()


def test_the_loss_kinds_read_the_perceiving_learners_z(learner):
    perceiving = load_learner(LearnerConfig(method="segments"))
    kicked, _ = play_passive(perceiving, PredictionLoss(perceiving), ALL_FORCES, PASSIVE_START, 8, None, NOISY_A)
    still, _ = play_passive(perceiving, PredictionLoss(perceiving), ALL_FORCES, PASSIVE_START, 8)
    assert kicked.min() > 100 * still.max() > 0  # through noise z stays unsure, so the still world's loss stays
    signal = ScoredFrames(loss_kind(perceiving, "loss_drop"))
    drop, _ = play_passive(perceiving, signal, ALL_FORCES, PASSIVE_START, 8)
    # z moves only when a free-motion segment is scored, so only those actions' loss drops are other than 0.
    scores = np.diff(signal.scored, prepend=0) > 0
    assert (drop[~scores] == 0).all() and (drop[scores] != 0).any()


class ScoredFrames:
    """A reward signal that also records the perceiving learner's frames scored after each action."""

    def __init__(self, signal):
        self.signal, self.scored = signal, []

    def begin(self, world, inference, setup, question):
        self.signal.begin(world, inference, setup, question)

    def reward(self, world, inference, frames):
        reward = self.signal.reward(world, inference, frames)
        self.scored.append(inference.frames_scored)
        return reward


def test_the_loss_has_no_question_form(learner, tmp_path, capsys):
    with pytest.raises(InputError, match="no question-directed form"):
        PredictionLoss(learner).begin(0, learner.inference(), ALL_FORCES, "mass")
    args = ["experimenter", "train", "--set", "reward.kind=loss", "--set", "questions=random"]
    assert main([*args, "--set", f"run_dir={tmp_path}"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("physlearn experimenter: error: questions: reward.kind=loss has no") and "\n" not in err
