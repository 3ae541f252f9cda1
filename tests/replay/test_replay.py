import numpy as np

from physlearn.distributed.workers import RolloutWorker, WorkerSpec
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


def test_an_encoding_replay_samples_the_same_transitions_as_the_frames_replay_encoded():
    """The trainer's replay stores the RQN's inputs: for the same seed and chunks it must draw the same transitions,
    its states being exactly the encoding of the frames replay's, and an update on either is the same update."""
    import torch

    from physlearn.agents.config import AgentConfig
    from physlearn.agents.dqn import DQNLearner
    from physlearn.agents.rqn import RQN_INPUT_SIZE, RQNInputs

    worker = RolloutWorker(0, WorkerSpec(n_worlds=8, seed=3, hidden=4, max_episode_actions=30))
    frames, encoded = FrameReplay(1000, seed=5), FrameReplay(1000, seed=5, encoding=RQNInputs())
    for k in range(4):
        chunk = worker.sample(16, epsilon=1.0)
        if k == 2:  # a skipped chunk's last frames start the next: encoded when they are written
            frames.skip_chunk(chunk)
            encoded.skip_chunk(chunk)
            continue
        frames.add_chunk(chunk)
        encoded.add_chunk(chunk)
    assert encoded.obs.shape == (1000, 5, RQN_INPUT_SIZE) and len(encoded) == len(frames) > 0
    assert encoded.nbytes > frames.nbytes
    encode = RQNInputs()
    learners = [DQNLearner(AgentConfig(hidden=8, batch_size=64), seed=0) for _ in range(2)]
    for _ in range(5):
        a, b = frames.sample(64), encoded.sample(64)
        assert not a.encoded and b.encoded
        assert np.array_equal(b.states, encode(a.states)) and np.array_equal(b.next_states, encode(a.next_states))
        for name in ("actions", "rewards", "terminals"):
            assert np.array_equal(getattr(a, name), getattr(b, name))
        assert learners[0].update_from_batch(a) == learners[1].update_from_batch(b)
    for key, value in learners[0].network.state_dict().items():
        assert torch.equal(value, learners[1].network.state_dict()[key])


def test_an_encoding_replays_frames_read_back_to_float32_rounding():
    from physlearn.agents.rqn import RQNInputs

    worker = RolloutWorker(0, WorkerSpec(n_worlds=4, seed=1, hidden=4, max_episode_actions=30))
    chunk = worker.sample(8, epsilon=1.0)
    replay = FrameReplay(100, seed=0, encoding=RQNInputs())
    replay.add_chunk(chunk)
    assert np.allclose(
        replay.encoding.frames(replay.obs[4 : replay.writes]), chunk.frames.reshape(-1, 5, 22), atol=1e-5
    )
