"""Stable-Baselines3 trains on the env (the README's "Using other RL libraries" example, tiny budgets).

SB3 is in the test extra, so CI runs these; they skip only where it is not installed.
"""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
import torch

import physlearn  # noqa: F401  registers the env ids
from physlearn.envs.wrappers import FlatObservation

sb3 = pytest.importorskip("stable_baselines3")
from stable_baselines3.common.env_checker import check_env  # noqa: E402
from stable_baselines3.common.env_util import make_vec_env  # noqa: E402

UNCONVENTIONAL = "unconventional shape"


def _parameters(model) -> list[torch.Tensor]:
    return [p.detach().clone() for p in model.policy.parameters()]


def _changed(before: list[torch.Tensor], model) -> bool:
    return any(not torch.equal(a, b) for a, b in zip(before, model.policy.parameters()))


def test_sb3_checker_warns_about_the_frame_stack_and_accepts_the_flat_env():
    with pytest.warns(UserWarning, match=UNCONVENTIONAL):
        check_env(gym.make("physlearn/PuckWorld-v0").unwrapped)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(FlatObservation(gym.make("physlearn/PuckWorld-v0").unwrapped))
    assert not [w for w in caught if UNCONVENTIONAL in str(w.message)]


def test_dqn_learns_from_the_flat_env():
    env = make_vec_env(
        "physlearn/PuckWorldFlat-v0", n_envs=2, seed=0, env_kwargs={"end_on_catch": True, "max_actions": 50}
    )
    model = sb3.DQN("MlpPolicy", env, learning_starts=64, train_freq=4, batch_size=32, buffer_size=1000, seed=0)
    assert model.observation_space.shape == (110,)
    before = _parameters(model)
    model.learn(total_timesteps=300)
    assert model.num_timesteps >= 300 and _changed(before, model)
    actions, _ = model.predict(env.reset(), deterministic=True)
    assert actions.shape == (2,) and set(actions.tolist()) <= set(range(6))


def test_ppo_learns_from_the_flat_env():
    env = make_vec_env("physlearn/PuckWorldFlat-v0", n_envs=2, seed=0, env_kwargs={"max_actions": 50})
    model = sb3.PPO("MlpPolicy", env, n_steps=64, batch_size=64, n_epochs=2, seed=0)
    before = _parameters(model)
    model.learn(total_timesteps=128)
    assert model.num_timesteps >= 128 and _changed(before, model)


def test_ppo_trains_on_the_curiosity_reward_of_one_shared_online_predictor():
    """The example (python -m physlearn.examples.curiosity_sb3) at a tiny budget: every env step of both envs trains
    the one predictor, the reward PPO learns from is the loss drop alone (extrinsic weight 0), and the untrained
    predictor's loss falls as it learns online."""
    from physlearn.examples.curiosity_sb3 import train

    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # 5-sample updates: more threads only contend (2 s of CPU here, minutes on a busy box)
    try:
        run = train(256, n_envs=2, n_steps=64, max_actions=50, seed=0)
    finally:
        torch.set_num_threads(threads)
    assert run.model.num_timesteps >= 256 and len(run.steps) == run.model.num_timesteps
    assert run.signal.predictor.updates == len(run.steps)
    assert all(step["reward"] == pytest.approx(step["intrinsic_reward"], rel=1e-5) for step in run.steps)
    assert any(step["extrinsic_reward"] != 0.0 for step in run.steps)  # there was an extrinsic reward to leave out
    losses = [step["predictor_loss"] for step in run.steps]
    assert np.mean(losses[-64:]) < np.mean(losses[:64])
