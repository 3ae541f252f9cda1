"""The learner's optimised update computes what a plain DQN update written out in full computes.

``DQNLearner.update_from_batch`` is written for speed (fused Adam, a fused gradient clip, Double DQN's two passes
over the next states as one, the target as one ``addcmul``); these tests pin its learning to a reference that
spells out every step: the Double DQN or plain target, the Huber or squared loss, the gradient-norm clip and Adam's
update rule, so an optimisation can never change what the agent learns.
"""

import copy

import numpy as np
import pytest
import torch

from physlearn.agents import AgentConfig, RQNetwork
from physlearn.agents.dqn import DQNLearner
from physlearn.replay import ReplayBatch

BATCH = 64


class ReferenceDQN:
    """The update of ``physlearn/agents/dqn.py``'s module doc, one plain step after another (Adam by hand)."""

    def __init__(self, learner: DQNLearner):
        self.config = learner.config
        self.network = copy.deepcopy(learner.network)
        self.target = copy.deepcopy(learner.target)
        self.params = list(self.network.parameters())
        self.m = [torch.zeros_like(p) for p in self.params]
        self.v = [torch.zeros_like(p) for p in self.params]
        self.steps = 0
        self.updates = 0

    def loss(self, batch: ReplayBatch) -> torch.Tensor:
        c = self.config
        states, next_states = torch.tensor(batch.states), torch.tensor(batch.next_states)
        with torch.no_grad():
            target_q = self.target(next_states)
            if c.double:
                chosen = self.network(next_states).argmax(dim=1)
            else:
                chosen = target_q.argmax(dim=1)
            next_value = target_q[torch.arange(len(chosen)), chosen]
            not_caught = 1.0 - torch.tensor(batch.terminals)
            target = torch.tensor(batch.rewards) + c.gamma * not_caught * next_value
        q_all = self.network(states)
        q = q_all[torch.arange(len(batch)), torch.tensor(batch.actions)]
        error = q - target
        if c.huber:
            per_sample = torch.where(error.abs() < 1.0, 0.5 * error**2, error.abs() - 0.5)
        else:
            per_sample = 0.5 * error**2
        return per_sample.mean()

    def update(self, batch: ReplayBatch) -> float:
        c = self.config
        for p in self.params:
            p.grad = None
        loss = self.loss(batch)
        loss.backward()
        grads = [p.grad for p in self.params]
        if c.grad_clip > 0:
            norm = torch.sqrt(sum((g**2).sum() for g in grads))
            scale = min(1.0, c.grad_clip / (float(norm) + 1e-6))
            grads = [g * scale for g in grads]
        self.steps += 1
        beta1, beta2, eps = 0.9, 0.999, 1e-8
        with torch.no_grad():
            for p, g, m, v in zip(self.params, grads, self.m, self.v):
                m.mul_(beta1).add_((1 - beta1) * g)
                v.mul_(beta2).add_((1 - beta2) * g * g)
                m_hat = m / (1 - beta1**self.steps)
                v_hat = v / (1 - beta2**self.steps)
                p.sub_(c.lr * m_hat / (v_hat.sqrt() + eps))
        self.updates += 1
        if self.updates % c.target_update_every == 0:
            self.target.load_state_dict(self.network.state_dict())
        return float(loss.detach())


def random_batch(rng: np.random.Generator, size: int = BATCH) -> ReplayBatch:
    """States around the arena's scale, rewards large enough for the Huber loss's linear part, some catches."""
    return ReplayBatch(
        states=rng.normal(0.0, 2.0, size=(size, 5, 22)).astype(np.float32),
        actions=rng.integers(0, 6, size=size).astype(np.int64),
        rewards=rng.normal(0.0, 3.0, size=size).astype(np.float32),
        next_states=rng.normal(0.0, 2.0, size=(size, 5, 22)).astype(np.float32),
        terminals=(rng.random(size) < 0.2).astype(np.float32),
    )


def assert_same_weights(learner: DQNLearner, reference: ReferenceDQN) -> None:
    for name, value in learner.network.state_dict().items():
        torch.testing.assert_close(value, reference.network.state_dict()[name], rtol=1e-4, atol=1e-6, msg=name)
    for name, value in learner.target.state_dict().items():
        torch.testing.assert_close(value, reference.target.state_dict()[name], rtol=1e-4, atol=1e-6, msg=name)


CONFIGS = {
    "defaults (Double DQN, Huber, clip 10)": AgentConfig(hidden=8),
    "plain DQN, squared loss, no clip": AgentConfig(hidden=8, double=False, huber=False, grad_clip=0.0),
    "a clip that binds, target copied every 2 updates": AgentConfig(hidden=8, grad_clip=0.05, target_update_every=2),
}


@pytest.mark.parametrize("config", CONFIGS.values(), ids=CONFIGS.keys())
def test_the_update_gives_the_reference_loss_and_weights(config):
    learner = DQNLearner(config, seed=3)
    with torch.no_grad():  # a target that differs from the online network (its input scaling is the same constant)
        for p in learner.target.parameters():
            p.add_(0.05)
    reference = ReferenceDQN(learner)
    rng = np.random.default_rng(0)
    for _ in range(5):  # several updates: Adam's moments and bias correction, and target copies, are in the check
        batch = random_batch(rng)
        metrics = learner.update_from_batch(batch)
        expected = reference.update(batch)
        assert metrics["agent/td_loss"] == pytest.approx(expected, rel=1e-5)
        assert_same_weights(learner, reference)
    assert learner.updates == 5
    # the weights moved, so equal weights above are not two networks that never learnt
    start = DQNLearner(config, seed=3).network.state_dict()
    assert any(not torch.equal(v, start[k]) for k, v in learner.network.state_dict().items())


def test_the_update_at_the_agents_batch_size_and_hidden_size_matches_the_reference():
    learner = DQNLearner(AgentConfig(), seed=1)  # hidden 22, batch 512: the size the speed work measured
    reference = ReferenceDQN(learner)
    batch = random_batch(np.random.default_rng(1), size=learner.config.batch_size)
    assert learner.update_from_batch(batch)["agent/td_loss"] == pytest.approx(reference.update(batch), rel=1e-5)
    assert_same_weights(learner, reference)


def test_the_q_mean_metric_is_the_mean_q_of_the_taken_actions():
    learner = DQNLearner(AgentConfig(hidden=8), seed=0)
    batch = random_batch(np.random.default_rng(2))
    with torch.no_grad():
        q = learner.network(torch.tensor(batch.states))[torch.arange(BATCH), torch.tensor(batch.actions)]
    assert learner.update_from_batch(batch)["agent/q_mean"] == pytest.approx(float(q.mean()), rel=1e-5)


def test_a_state_saved_by_a_non_fused_adam_loads_and_keeps_learning_like_the_reference():
    """A checkpoint written before Adam ran fused: loading it must not switch the learner back to the slow loop,
    and the Adam moments it carries must be the ones the next update uses."""
    config = AgentConfig(hidden=8)
    old = DQNLearner(config, seed=5)
    old.optimizer = torch.optim.Adam(old.network.parameters(), lr=config.lr)  # the optimiser before this change
    rng = np.random.default_rng(3)
    for _ in range(3):
        old.update_from_batch(random_batch(rng))
    state = old.get_state()
    learner = DQNLearner(config, seed=9)
    learner.set_state(state)
    assert all(group["fused"] for group in learner.optimizer.param_groups)
    assert all(group["lr"] == config.lr for group in learner.optimizer.param_groups)
    batch = random_batch(rng)
    old.update_from_batch(batch)
    learner.update_from_batch(batch)
    for name, value in learner.network.state_dict().items():
        torch.testing.assert_close(value, old.network.state_dict()[name], rtol=1e-4, atol=1e-6, msg=name)


def test_the_paired_evaluation_is_each_networks_own_q_values():
    learner = DQNLearner(AgentConfig(hidden=8), seed=4)
    with torch.no_grad():
        for p in learner.target.parameters():
            p.mul_(0.5).sub_(0.1)
    states = torch.tensor(random_batch(np.random.default_rng(5)).next_states)
    target_q, online_q = learner.paired(learner.target, learner.network, states)
    with torch.no_grad():
        torch.testing.assert_close(target_q, learner.target(states), rtol=1e-5, atol=1e-6)
        torch.testing.assert_close(online_q, learner.network(states), rtol=1e-5, atol=1e-6)


def test_making_a_learner_draws_from_the_seeded_stream_what_it_drew_before():
    """The paired network's own initial weights are overwritten, so making it must not move torch's random stream
    (whatever a run creates after its learner, e.g. a predictor, starts from the same weights as before)."""
    torch.manual_seed(11)
    RQNetwork(AgentConfig().hidden)  # all a learner drew before the paired network
    expected_next = torch.rand(3)
    DQNLearner(AgentConfig(), seed=11)
    assert torch.equal(torch.rand(3), expected_next)
