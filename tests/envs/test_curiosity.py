"""The curiosity wrapper: its intrinsic reward is the online predictor's loss (or loss drop) on the action's own
frames, computed here by hand from the frames and a twin of the predictor, and the weights mix it as they say."""

from __future__ import annotations

import copy

import gymnasium as gym
import numpy as np
import pytest
import torch

import physlearn  # noqa: F401  registers the env ids
from physlearn.envs.curiosity import CuriosityReward
from physlearn.models.factory import ModelConfig
from physlearn.models.lstm import WorldPredictor, weighted_loss
from physlearn.training.predictor_reward import PredictorReward
from physlearn.world.layout import HELD, PUCKS

SETUP = [0, 3, 0, 3, -3, 0, "B"]
ACTIONS = [1, 1, 3, 5, 0, 2, 4, 4]
LAMBDA_FREE, LAMBDA_HELD = 2.0, 3.0


@pytest.fixture(autouse=True)
def one_thread():
    """5-sample updates: more torch threads only contend."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


def signal(kind: str, learn: bool = True) -> PredictorReward:
    torch.manual_seed(0)
    model = WorldPredictor(ModelConfig(hidden=8))
    return PredictorReward.fresh(model, kind, lr=1e-2, learn=learn, lambda_free=LAMBDA_FREE, lambda_held=LAMBDA_HELD)


def windows(previous: np.ndarray, frames: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The action's 5 samples by hand: frame f's input is the 5 frames before it, its target the pucks of f."""
    sequence = np.concatenate([previous, frames])
    inputs = np.stack([sequence[f : f + 5] for f in range(5)])
    return inputs, sequence[5:, PUCKS]


def lambda_of(frames: np.ndarray) -> float:
    return LAMBDA_HELD if frames[0, HELD].any() else LAMBDA_FREE


def play(env: gym.Env, check, snapshot=lambda: None) -> None:
    """Step ``env`` through ACTIONS; after each step ``check(frames before, frames, info, reward, snapshot)`` with
    what ``snapshot()`` returned just before the step."""
    obs, _ = env.reset(seed=3)
    for action in ACTIONS:
        previous, before = CuriosityReward.frames_of(obs), snapshot()
        obs, reward, _, _, info = env.step(action)
        check(previous, CuriosityReward.frames_of(obs), info, reward, before)


def test_the_loss_reward_is_lambda_times_the_frozen_predictors_loss_on_the_actions_frames():
    frozen = signal("loss", learn=False)
    env = CuriosityReward(gym.make("physlearn/PuckWorld-v0", setup=SETUP), frozen, extrinsic_weight=0.0)
    rewards = []

    def check(previous, frames, info, reward, _):
        inputs, targets = windows(previous, frames)
        with torch.no_grad():
            x, y = torch.as_tensor(inputs), torch.as_tensor(targets)
            loss = weighted_loss(frozen.predictor.model(x), y, frozen.predictor.weights, reduce=False).mean().item()
        assert info["predictor_loss_before"] == pytest.approx(loss, rel=1e-5)
        assert info["intrinsic_reward"] == pytest.approx(lambda_of(frames) * loss, rel=1e-5)
        assert reward == info["intrinsic_reward"] and info["intrinsic_kind"] == "loss"
        rewards.append(reward)

    play(env, check)
    assert frozen.predictor.updates == 0 and len(set(rewards)) == len(ACTIONS)  # frozen, and every frame its own


def test_the_loss_drop_is_the_drop_of_the_update_on_that_actions_frames():
    learning = signal("loss_drop")
    env = CuriosityReward(gym.make("physlearn/PuckWorld-v0", setup=SETUP), learning)

    def check(previous, frames, info, reward, twin):
        before, after = twin.train(*windows(previous, frames))  # the same update, by the twin
        assert info["predictor_loss_before"] == pytest.approx(before.mean(), rel=1e-5)
        assert info["predictor_loss_after"] == pytest.approx(after.mean(), rel=1e-5)
        assert info["intrinsic_reward"] == pytest.approx(lambda_of(frames) * (before - after).mean(), rel=1e-4)
        assert reward == pytest.approx(info["extrinsic_reward"] + info["intrinsic_reward"])
        assert info["predictor_loss_after"] < info["predictor_loss_before"]  # lr 1e-2: the update lowered it

    play(env, check, snapshot=lambda: copy.deepcopy(learning.predictor))  # the predictor as each action finds it
    assert learning.predictor.updates == len(ACTIONS)


def test_the_weights_mix_the_rewards_and_a_zero_weight_leaves_the_envs_reward():
    bare = gym.make("physlearn/PuckWorld-v0", setup=SETUP)
    bare.reset(seed=3)
    expected = [bare.step(a)[1] for a in ACTIONS]
    seen = {}
    for weights in [(1.0, 0.0), (0.5, 4.0)]:
        extrinsic_weight, intrinsic_weight = weights
        env = CuriosityReward(
            gym.make("physlearn/PuckWorld-v0", setup=SETUP),
            signal("loss_drop"),
            extrinsic_weight=extrinsic_weight,
            intrinsic_weight=intrinsic_weight,
        )
        env.reset(seed=3)
        steps = [env.step(a) for a in ACTIONS]
        assert [info["extrinsic_reward"] for *_, info in steps] == expected  # the env's own reward, untouched
        seen[weights] = [(reward, info["intrinsic_reward"]) for _, reward, _, _, info in steps]
    assert [reward for reward, _ in seen[1.0, 0.0]] == expected
    for (reward, intrinsic), extrinsic in zip(seen[0.5, 4.0], expected):
        assert intrinsic != 0.0 and reward == pytest.approx(0.5 * extrinsic + 4.0 * intrinsic)


def test_the_flat_env_gives_the_same_rewards():
    rewards = {}
    for env_id in ("physlearn/PuckWorld-v0", "physlearn/PuckWorldFlat-v0"):
        env = CuriosityReward(gym.make(env_id, setup=SETUP), signal("loss_drop"))
        env.reset(seed=3)
        rewards[env_id] = [env.step(a)[1] for a in ACTIONS]
    assert rewards["physlearn/PuckWorld-v0"] == rewards["physlearn/PuckWorldFlat-v0"]


def test_a_loss_drop_needs_a_learning_predictor_and_a_kind_must_be_known():
    with pytest.raises(ValueError, match="loss_drop needs a learning predictor"):
        signal("loss_drop", learn=False)
    with pytest.raises(ValueError, match="kind must be one of"):
        signal("info_gain")
