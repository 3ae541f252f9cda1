"""One episode engine: rollout workers, catch evaluation, the video and the envs step worlds through it."""

from __future__ import annotations

import numpy as np

from physlearn.agents.random_agent import RandomAgent
from physlearn.distributed.workers import RolloutWorker, WorkerSpec, worker_seeds
from physlearn.envs import PuckWorldEnv
from physlearn.envs.episodes import EpisodeBatch, record_frames
from physlearn.evaluation.catch import play_catch_episodes
from physlearn.world.constants import FRAMES_PER_ACTION, OPENING_FRAMES
from physlearn.world.setups import WorldSetup
from physlearn.world.start_states import sample_start

WORLD = [3, 0, -3, 0, 0, 3, "A"]


def test_rollout_worker_and_catch_evaluation_play_the_same_episodes_for_the_same_seed():
    seed, worlds, limit = 21, 16, 60
    spec = WorkerSpec(n_worlds=worlds, seed=seed, max_episode_actions=limit, policy="random", end_on_catch=True)
    worker = RolloutWorker(0, spec)
    chunk = worker.sample(limit, epsilon=1.0)
    first_episode = {}
    for end in chunk.episodes:
        first_episode.setdefault(end.world, end)
    assert sorted(first_episode) == list(range(worlds))  # every world ended its first episode within the limit
    agent_seed, world_seed = worker_seeds(seed, worker=0)
    evaluated = play_catch_episodes(
        RandomAgent(int(agent_seed.generate_state(1)[0])), worlds, seed=world_seed, max_actions=limit
    )
    assert evaluated == [first_episode[m] for m in range(worlds)]
    caught = [e.caught for e in evaluated]
    assert any(caught) and not all(caught)  # both ways an episode ends were compared


def test_record_frames_are_the_single_env_episode():
    rng = np.random.default_rng(4)
    start = sample_start(rng)
    actions = rng.integers(0, 6, 12)

    class Scripted:
        def __init__(self):
            self.t = 0

        def select_action(self, states, epsilon):
            assert states.shape == (1, FRAMES_PER_ACTION, 22) and states.dtype == np.float32
            self.t += 1
            return np.array([actions[self.t - 1]])

    frames = record_frames(Scripted(), WORLD, start, len(actions), epsilon=0.0, seed=0)
    assert frames.shape == (OPENING_FRAMES + FRAMES_PER_ACTION * len(actions), 22)
    env = PuckWorldEnv(max_actions=None)
    obs, _ = env.reset(options={"setup": WORLD, "start": start.to_dict()})
    np.testing.assert_allclose(frames[:OPENING_FRAMES], obs, atol=1e-5)
    for t, action in enumerate(actions):
        obs, *_ = env.step(int(action))
        np.testing.assert_allclose(
            frames[OPENING_FRAMES + FRAMES_PER_ACTION * t : OPENING_FRAMES + FRAMES_PER_ACTION * (t + 1)],
            obs,
            atol=1e-5,
        )
    # start None: the start state is drawn from the seed, the same one each time
    again = record_frames(RandomAgent(0), WORLD, None, 4, 1.0, seed=3)
    np.testing.assert_array_equal(again, record_frames(RandomAgent(0), WORLD, None, 4, 1.0, seed=3))
    assert not np.array_equal(again, record_frames(RandomAgent(0), WORLD, None, 4, 1.0, seed=5))


def test_without_autoreset_an_ended_world_gives_no_more_transitions():
    engine = EpisodeBatch(2, end_on_catch=True, max_actions=3)
    engine.begin([WorldSetup.parse(WORLD)] * 2, [sample_start(np.random.default_rng(k)) for k in range(2)])
    ends = []
    for _ in range(5):
        step = engine.step(np.zeros(2, dtype=np.int64))
        ends.extend(step.ended)
    assert [(e.world, e.actions) for e in ends] == [(0, 3), (1, 3)]
    assert not step.transition.any() and not engine.live.any() and (step.extrinsic == 0).all()
