"""Windows from played actions, online updates measured before/after, and intrinsic rewards."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from physlearn.models.factory import ModelConfig
from physlearn.models.lstm import WorldPredictor
from physlearn.training.intrinsic import (
    IntrinsicConfig,
    OnlinePredictor,
    action_windows,
    intrinsic_rewards,
    per_action_mean,
)
from physlearn.world.layout import HELD, PUCKS


def test_windows_reach_back_into_the_previous_action_and_skip_new_episodes():
    rng = np.random.default_rng(0)
    previous = rng.random((3, 5, 22))
    frames = rng.random((4, 3, 5, 22))
    transition = np.ones((4, 3), dtype=bool)
    transition[1, 2] = False  # world 2 restarted: its action 1 is an opening
    inputs, targets, owner = action_windows(previous, frames, transition)
    assert len(inputs) == 5 * transition.sum()
    assert not ((owner[:, 0] == 1) & (owner[:, 1] == 2)).any()
    k = np.flatnonzero((owner[:, 0] == 2) & (owner[:, 1] == 1))[3]  # frame 3 of action 2, world 1
    np.testing.assert_array_equal(inputs[k], np.concatenate([frames[1, 1, 3:], frames[2, 1, :3]]))
    np.testing.assert_array_equal(targets[k], frames[2, 1, 3, PUCKS])
    first = np.flatnonzero((owner[:, 0] == 0) & (owner[:, 1] == 0))[
        0
    ]  # frame 0 of action 0: all context from `previous`
    np.testing.assert_array_equal(inputs[first], previous[0])


def _learnable_samples(n=512, seed=0):
    rng = np.random.default_rng(seed)
    inputs = rng.normal(size=(n, 5, 22)).astype(np.float32)
    targets = inputs[:, -1, PUCKS] + 0.5  # a constant shift: easy to learn
    return inputs, targets


def test_online_updates_report_loss_before_and_after_each_minibatch():
    torch.manual_seed(0)
    online = OnlinePredictor(WorldPredictor(ModelConfig(hidden=8)), torch.full((4,), 0.25), lr=1e-2, batch_size=64)
    inputs, targets = _learnable_samples()
    before, after = online.train(inputs, targets)
    assert before.shape == after.shape == (512,)
    assert (after < before).mean() > 0.9  # each minibatch's own update lowered its loss
    assert online.updates == 8 and online.samples_seen == 512
    again = online.losses(inputs, targets)
    assert again.mean() < before.mean()
    _, unmeasured = online.train(inputs, targets, measure=False)
    assert np.isnan(unmeasured).all()


def test_intrinsic_reward_is_lambda_times_mean_signal_per_action():
    before = np.array([1.0, 3.0, 2.0, 2.0, 5.0, 5.0])
    after = np.array([0.5, 2.5, 1.0, 1.0, 5.0, 5.0])
    owner = np.array([[0, 0], [0, 0], [0, 1], [0, 1], [1, 0], [1, 0]])
    frames = np.zeros((2, 2, 5, 22))
    frames[0, 1, :, HELD] = [1, 0, 0, 0]  # world 1 holds a puck during action 0
    config = IntrinsicConfig(kind="loss_drop", lambda_free=10.0, lambda_held=15.0)
    reward = intrinsic_rewards(config, before, after, owner, frames)
    assert reward.tolist() == [[10 * 0.5, 15 * 1.0], [0.0, 0.0]]
    loss = intrinsic_rewards(
        IntrinsicConfig(kind="loss", lambda_free=1.0, lambda_held=1.5), before, None, owner, frames
    )
    assert loss.tolist() == [[2.0, 3.0], [5.0, 0.0]]
    with pytest.raises(ValueError):
        intrinsic_rewards(config, before, None, owner, frames)


def test_per_action_mean_leaves_actions_without_samples_at_zero():
    mean = per_action_mean(np.array([2.0, 4.0]), np.array([[1, 1], [1, 1]]), (2, 2))
    assert mean.tolist() == [[0.0, 0.0], [0.0, 3.0]]
