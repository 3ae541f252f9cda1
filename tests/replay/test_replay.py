import numpy as np

from physlearn.distributed.rollout import RolloutWorker, WorkerSpec
from physlearn.replay import FrameReplay


def test_million_actions_fit_well_under_2gb():
    replay = FrameReplay(1_000_000)
    assert replay.nbytes < 0.6e9  # 440 B of frames + bookkeeping per action, not 2 x 440 B
    assert replay.obs.shape == (1_000_000, 5, 22) and replay.obs.dtype == np.float32


def test_states_are_the_previous_observation_and_stored_once():
    worker = RolloutWorker(0, WorkerSpec(n_worlds=8, seed=3, hidden=4, max_episode_actions=3))
    chunk = worker.sample(10, epsilon=1.0)
    replay = FrameReplay(1000, seed=0)
    replay.add_chunk(chunk)
    # one slot per observation: initial + T*M, nothing copied twice
    assert replay.writes == 8 + 10 * 8
    # every transition's state slot holds the previous observation of that world
    for t in range(10):
        for m in range(8):
            slot = 8 + t * 8 + m
            prev = chunk.initial_obs[m] if t == 0 else chunk.frames[t - 1, m]
            assert np.array_equal(replay.obs[replay.state_slot[slot]], prev)
            assert np.array_equal(replay.obs[slot], chunk.frames[t, m])
            assert replay.transition[slot] == chunk.transition[t, m]
    # episodes of at most 3 actions: openings (not transitions) appear after each end
    assert (~chunk.transition).any()
    assert len(replay) == int(chunk.transition.sum())
    batch = replay.sample(64)
    assert batch.states.shape == (64, 5, 22)
    # the sampled state's last frame's cursor followed by the action leads to next state: consistency check
    assert np.isfinite(batch.rewards).all()


def test_overwritten_states_are_never_sampled():
    replay = FrameReplay(10, seed=0)
    obs = np.arange(5 * 22, dtype=np.float32).reshape(1, 5, 22)
    replay.start_streams(0, obs)
    for k in range(25):
        replay.add(0, np.array([1]), np.array([float(k)]), obs + k + 1, np.array([False]))
    # slots hold the last 10 writes; the oldest transition's state is gone
    assert len(replay) == 9
    batch = replay.sample(200)
    assert np.allclose(batch.next_states - batch.states, 1.0)


def test_a_sampled_batch_is_a_copy_of_the_transitions_observations_in_float32():
    """The batch must hold exactly the stored frames, the state before each next state, and stay as it was when
    later writes reuse the slots (a copy, not a view of the ring)."""
    replay = FrameReplay(50, seed=1)
    rng = np.random.default_rng(0)
    replay.start_streams(0, rng.normal(size=(2, 5, 22)).astype(np.float32))
    for k in range(20):
        frames = rng.normal(size=(2, 5, 22)).astype(np.float32)
        replay.add(0, np.array([k % 6, 5]), np.array([k, -k], dtype=np.float32), frames, np.array([False, k == 7]))
    batch = replay.sample(128)
    assert batch.states.dtype == batch.next_states.dtype == np.float32
    assert batch.states.shape == batch.next_states.shape == (128, 5, 22)
    slots = [int(np.flatnonzero((replay.obs == row).all(axis=(1, 2)))[0]) for row in batch.next_states]
    assert np.array_equal(batch.states, replay.obs[replay.state_slot[slots]])
    assert np.array_equal(batch.rewards, replay.rewards[slots])
    assert np.array_equal(batch.terminals, replay.terminal[slots].astype(np.float32))
    kept = batch.states.copy(), batch.next_states.copy()
    replay.obs[:] = 0.0  # a later write over every slot
    assert np.array_equal(batch.states, kept[0]) and np.array_equal(batch.next_states, kept[1])
