import numpy as np
import pytest
import torch

from physlearn.agents import AgentConfig, EpsilonConfig, RandomAgent, RQNActor, RQNetwork
from physlearn.agents.config import RQNTrainingConfig
from physlearn.agents.dqn import DQNLearner, load_learner_checkpoint
from physlearn.agents.rqn import RQN_INPUT_SIZE, input_scaling, reach_features
from physlearn.agents.trainer import RQNTrainer
from physlearn.distributed.workers import RolloutWorker, WorkerSpec
from physlearn.errors import InputError
from physlearn.replay import ReplayBatch
from physlearn.runs import save_checkpoint
from physlearn.world.constants import GRAB_RADIUS
from physlearn.world.cursor import Action
from physlearn.world.layout import CURSOR, puck_view


def test_epsilon_schedule_matches_the_seed():
    s = EpsilonConfig()
    assert s.value(0) == pytest.approx(0.99)
    assert s.value(1) == pytest.approx(0.99)  # decays after every two episodes
    assert s.value(2) == pytest.approx(0.99 * 0.9995)
    assert s.value(2730) > 0.5 > s.value(2760)  # the seed: the first 2730 episodes above 0.5
    assert s.value(10**6) == pytest.approx(0.01)
    assert EpsilonConfig(0.5, 0.5, 1, 0.1).value(3) == pytest.approx(0.1)


def test_network_shapes_and_hidden_size():
    net = RQNetwork(hidden=7)
    q = net(torch.zeros(3, 5, 22))
    assert q.shape == (3, 6)
    assert net.lstm.hidden_size == 7 and net.lstm.input_size == RQN_INPUT_SIZE == 22 + 12


def test_reach_features_say_which_puck_is_within_grab_reach():
    """Offsets scaled like positions; the distance reads -1 on the puck, -0.5 at the grab radius, 1 when far."""
    frame = np.zeros((1, 22))
    frame[0, CURSOR] = (3.0, 2.0)
    pucks = puck_view(frame)[0]
    pucks[0, 0:2] = (3.0, 2.0)  # under the cursor
    pucks[1, 0:2] = (3.0 + GRAB_RADIUS, 2.0)  # at the edge of reach
    pucks[2, 0:2] = (3.0, 2.0 - 2 * GRAB_RADIUS)  # two radii below
    pucks[3, 0:2] = (0.0, 0.0)  # far
    features = reach_features(torch.tensor(frame, dtype=torch.float32))[0].numpy()
    offsets, closeness = features[:8].reshape(4, 2), features[8:]
    assert np.allclose(offsets[1], (GRAB_RADIUS / 3.0, 0.0)) and np.allclose(offsets[3], (-1.0, -1.0))
    assert np.allclose(closeness, (-1.0, -0.5, 0.0, 1.0))
    within_reach = closeness <= -0.5
    assert within_reach.tolist() == [True, True, False, False]


def test_a_checkpoint_without_reach_features_is_refused_by_name(tmp_path):
    old = DQNLearner(AgentConfig(hidden=5))
    old.network.lstm = torch.nn.LSTM(22, 5, batch_first=True)  # the dissertation's input: 22 columns
    path = tmp_path / "old.pt"
    save_checkpoint(path, old.get_state(), {})
    with pytest.raises(InputError, match="22 inputs per frame.*before the reach features"):
        load_learner_checkpoint(DQNLearner(AgentConfig(hidden=5)), path)


def test_input_scaling_uses_named_slices():
    offset, scale = input_scaling()
    frame = np.zeros((1, 22))
    frame[0, CURSOR] = (6.0, 4.0)
    puck_view(frame)[0, :, 0:2] = (0.0, 0.0)
    x = (frame - offset) * scale
    assert np.allclose(x[0, CURSOR], 1.0)
    assert np.allclose(puck_view(x)[0, :, 0:2], -1.0)


def test_epsilon_greedy_explores_at_the_given_rate():
    actor = RQNActor(hidden=4, seed=0)
    states = np.random.default_rng(0).normal(size=(4000, 5, 22)).astype(np.float32)
    greedy = actor.greedy(states)
    assert (actor.select_action(states, 0.0) == greedy).all()
    acted = actor.select_action(states, 0.5)
    # half explore, 5/6 of those pick another action
    assert 0.35 < (acted != greedy).mean() < 0.48


def test_random_agent_interface():
    agent = RandomAgent(1)
    a = agent.select_action(np.zeros((100, 5, 22)))
    assert a.shape == (100,) and a.min() >= 0 and a.max() <= 5 and len(set(a)) == 6
    assert agent.update() is False


def test_learner_reduces_td_error_and_copies_target():
    learner = DQNLearner(AgentConfig(hidden=8, gamma=0.0, lr=1e-2, target_update_every=10), seed=0)
    rng = np.random.default_rng(0)
    batch = ReplayBatch(
        states=rng.normal(size=(64, 5, 22)).astype(np.float32),
        actions=rng.integers(0, 6, 64),
        rewards=np.full(64, 2.0, dtype=np.float32),
        next_states=rng.normal(size=(64, 5, 22)).astype(np.float32),
        terminals=np.zeros(64, dtype=np.float32),
    )
    first = learner.update_from_batch(batch)["agent/td_loss"]
    for _ in range(9):
        last = learner.update_from_batch(batch)["agent/td_loss"]
    assert last < first
    assert learner.updates == 10 and learner.target_copies == 1
    for k, v in learner.network.state_dict().items():
        assert torch.equal(v, learner.target.state_dict()[k])


def test_a_loaded_agent_learns_at_the_rate_of_the_config_that_loads_it():
    """An optimiser's state carries its saved learning rate; loading must not override ``agent.lr``."""
    trained = DQNLearner(AgentConfig(hidden=8, lr=1e-3), seed=0)
    loader = DQNLearner(AgentConfig(hidden=8, lr=1e-4), seed=1)
    loader.set_state(trained.get_state())
    assert [group["lr"] for group in loader.optimizer.param_groups] == [1e-4]
    assert all(torch.equal(v, trained.network.state_dict()[k]) for k, v in loader.network.state_dict().items())


def test_the_trainer_learns_a_reward_attached_to_the_action_that_earned_it():
    """Sanity of the chunk -> replay -> Q-learning path: reward 1 for PLUS_X, played at random, is learnt greedily."""
    config = RQNTrainingConfig(
        agent=AgentConfig(hidden=8, gamma=0.5, lr=3e-3, batch_size=64),
        learn_start=1,
        replay_ratio=16.0,
    )
    trainer = RQNTrainer(config, seed=0, publish=lambda weights: 0, device="cpu")
    worker = RolloutWorker(0, WorkerSpec(n_worlds=8, seed=1, hidden=8, max_episode_actions=40))
    for _ in range(12):
        chunk = worker.sample(16, epsilon=1.0)
        chunk.rewards = (chunk.actions == Action.PLUS_X).astype(np.float32) * chunk.transition
        trainer.observe(chunk)
        trainer.learn(chunk.n_transitions)
    batch = trainer.replay.sample(256)
    with torch.no_grad():
        greedy = trainer.learner.network(torch.as_tensor(batch.states), batch.encoded).argmax(dim=1).numpy()
    assert (greedy == Action.PLUS_X).mean() > 0.9
