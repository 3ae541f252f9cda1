import numpy as np

from physlearn.agents.config import AgentConfig
from physlearn.agents.dqn import DQNLearner
from physlearn.distributed.params import ParameterStore
from physlearn.distributed.runner import RayRunner, SerialRunner
from physlearn.distributed.workers import RolloutWorker, WorkerSpec
from physlearn.envs.rewards import CATCH_REWARD
from physlearn.world.layout import HELD

SPEC = WorkerSpec(n_worlds=6, seed=11, hidden=5, max_episode_actions=20)


def test_chunk_contents_and_episode_bookkeeping():
    w = RolloutWorker(0, SPEC)
    c = w.sample(40, epsilon=1.0)
    assert c.frames.shape == (40, 6, 5, 22) and c.actions.shape == (40, 6)
    assert c.initial_obs.shape == (6, 5, 22)
    assert w.sample(2, 1.0).initial_obs is None
    for episode in c.episodes:
        assert 1 <= episode.actions <= 20
    # a catch is terminal, rewarded +5, and the next frames of that world hold something
    t, m = np.nonzero(c.terminal)
    assert np.all(c.rewards[t, m] == CATCH_REWARD)
    assert np.all(c.frames[t, m, -1][:, HELD].sum(axis=-1) == 1)
    # after an episode end the world runs its opening action (NONE), which is no transition
    for tt in range(40):
        for mm in range(6):
            if not c.transition[tt, mm]:
                assert c.actions[tt, mm] == 0
                assert c.frames[tt, mm, -1][HELD].sum() == 0
    # every episode that ended before the last action was followed by one opening
    n_openings = int((~c.transition).sum())
    assert len(c.episodes) - 6 <= n_openings <= len(c.episodes)
    assert len(c.episodes) > 0


def test_serial_and_ray_give_the_same_chunk_for_the_same_seed(ray_session):
    learner = DQNLearner(AgentConfig(hidden=5), seed=0)
    serial_store, ray_store = ParameterStore(False), ParameterStore(True)
    serial_store.publish(learner.get_weights())
    ray_store.publish(learner.get_weights())
    serial = SerialRunner(1, SPEC)
    remote = RayRunner(1, SPEC)
    serial.submit(0, 16, 0.3, *serial_store.latest())
    remote.submit(0, 16, 0.3, *ray_store.latest())
    a, b = serial.collect(), remote.collect()
    remote.shutdown()
    for key in ("frames", "actions", "rewards", "terminal", "transition", "initial_obs"):
        assert np.array_equal(getattr(a, key), getattr(b, key)), key
    assert a.episodes == b.episodes
    assert a.version == b.version == 0


def test_worker_reports_the_version_it_acted_with():
    learner = DQNLearner(AgentConfig(hidden=5), seed=0)
    store = ParameterStore(False)
    w = RolloutWorker(0, SPEC)
    assert w.sample(1, 0.0).version == -1  # nothing published yet
    store.publish(learner.get_weights())
    store.publish(learner.get_weights())
    c = w.sample(1, 0.0, *store.latest())
    assert c.version == 1 and c.pulled
    c = w.sample(1, 0.0, *store.latest())
    assert c.version == 1 and not c.pulled
