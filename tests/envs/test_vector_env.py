"""The vector env over one batched simulator: spaces, agreement with the single env, autoreset."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

from physlearn.envs import ENV_ID, PuckWorldEnv, PuckWorldVectorEnv
from physlearn.envs.rewards import CATCH_REWARD
from physlearn.errors import InputError
from physlearn.world.constants import CURSOR_START, FRAMES_PER_ACTION
from physlearn.world.cursor import Action
from physlearn.world.layout import CURSOR, FRAME_SIZE, HELD
from physlearn.world.setups import random_setup
from physlearn.world.start_states import sample_start

NO_FORCES = [0, 0, 0, 0, 0, 0, "same"]
CATCHABLE_START = {"pos": [list(CURSOR_START), [1.0, 1.0], [5.0, 1.0], [5.0, 3.0]], "vel": [[0, 0]] * 4}


def _worlds(n: int, seed: int) -> tuple[list, list]:
    rng = np.random.default_rng(seed)
    setups = [random_setup(rng).to_list() for _ in range(n)]
    starts = [sample_start(rng).to_dict() for _ in range(n)]
    return setups, starts


def test_make_vec_uses_the_batched_vector_env():
    envs = gym.make_vec(ENV_ID, num_envs=3, vectorization_mode="vector_entry_point", max_actions=7)
    assert isinstance(envs.unwrapped, PuckWorldVectorEnv)
    assert envs.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert envs.num_envs == 3
    assert envs.observation_space.shape == (3, FRAMES_PER_ACTION, FRAME_SIZE)
    assert envs.single_action_space.n == 6
    obs, info = envs.reset(seed=0)
    assert obs.shape == (3, FRAMES_PER_ACTION, FRAME_SIZE) and obs.dtype == np.float32
    assert envs.observation_space.contains(obs)
    obs, reward, terminated, truncated, info = envs.step(envs.action_space.sample())
    assert reward.shape == terminated.shape == truncated.shape == (3,)
    assert info["setup"].shape == (3, 7) and info["held"].shape == (3,)


def test_frames_match_the_single_env():
    n, n_actions = 3, 12
    setups, starts = _worlds(n, seed=5)
    actions = np.random.default_rng(1).integers(0, 6, size=(n_actions, n))
    envs = PuckWorldVectorEnv(n)
    obs, info = envs.reset(seed=0, options={"setups": setups, "starts": starts})
    vector_obs, vector_rewards = [obs], []
    for step in actions:
        obs, reward, *_ = envs.step(step)
        vector_obs.append(obs)
        vector_rewards.append(reward)
    assert [list(row) for row in info["setup"]] == setups
    for m in range(n):
        env = PuckWorldEnv()
        single_obs, _ = env.reset(options={"setup": setups[m], "start": starts[m]})
        np.testing.assert_array_equal(vector_obs[0][m], single_obs)
        for t, action in enumerate(actions[:, m]):
            single_obs, reward, *_ = env.step(int(action))
            np.testing.assert_allclose(vector_obs[t + 1][m], single_obs, rtol=0, atol=1e-5)
            assert vector_rewards[t][m] == pytest.approx(reward, abs=1e-6)


def test_next_step_autoreset_after_termination():
    envs = PuckWorldVectorEnv(2, end_on_catch=True, max_actions=3, setup=NO_FORCES)
    envs.reset(seed=0, options={"start": CATCHABLE_START})
    # World 0 catches; world 1 only moves.
    obs, reward, terminated, truncated, info = envs.step(np.array([Action.CLICK, Action.PLUS_X]))
    assert terminated.tolist() == [True, False] and not truncated.any()
    assert reward[0] == pytest.approx(CATCH_REWARD) and info["caught"].tolist() == [True, False]
    # Next step: world 0's action is ignored, it is reset and shows its opening frames.
    obs, reward, terminated, truncated, info = envs.step(np.array([Action.PLUS_Y, Action.PLUS_X]))
    assert reward[0] == 0.0 and not terminated[0] and not truncated[0]
    np.testing.assert_allclose(obs[0][:, CURSOR], np.tile(CURSOR_START, (FRAMES_PER_ACTION, 1)))
    assert not obs[0][:, HELD].any() and info["held"][0] == -1
    assert obs[1][-1, CURSOR][0] > CURSOR_START[0] + 0.1
    # World 1 truncates on its third action; world 0's new episode counts from the autoreset step.
    _, _, terminated, truncated, _ = envs.step(np.array([Action.NONE, Action.NONE]))
    assert truncated.tolist() == [False, True]
    _, _, _, truncated, _ = envs.step(np.array([Action.NONE, Action.NONE]))
    assert truncated.tolist() == [False, False]
    _, _, _, truncated, _ = envs.step(np.array([Action.NONE, Action.NONE]))
    assert truncated.tolist() == [True, False]


def test_autoreset_draws_a_new_random_world():
    envs = PuckWorldVectorEnv(4, max_actions=1)
    first, info = envs.reset(seed=2)
    first_setups = info["setup"].copy()
    envs.step(np.zeros(4, dtype=int))
    reopened, _, _, _, info = envs.step(np.zeros(4, dtype=int))
    assert not np.array_equal(first, reopened)
    assert (info["setup"] != first_setups).any()


def test_batched_intrinsic_reward_is_added_except_on_autoreset():
    def bonus(prev_obs, actions, obs, info):
        assert prev_obs.shape == obs.shape == (2, FRAMES_PER_ACTION, FRAME_SIZE)
        return np.full(len(actions), 0.5)

    plain = PuckWorldVectorEnv(2, max_actions=1)
    curious = PuckWorldVectorEnv(2, max_actions=1, intrinsic_reward=bonus)
    plain.reset(seed=9)
    curious.reset(seed=9)
    actions = np.array([Action.PLUS_X, Action.MINUS_Y])
    _, base, *_ = plain.step(actions)
    _, reward, _, truncated, info = curious.step(actions)
    np.testing.assert_allclose(reward, base + 0.5)
    assert truncated.all()
    _, reward, _, _, info = curious.step(actions)
    np.testing.assert_array_equal(reward, 0.0)
    np.testing.assert_array_equal(info["intrinsic_reward"], 0.0)


def test_same_seed_same_worlds():
    a, b = PuckWorldVectorEnv(3), PuckWorldVectorEnv(3)
    np.testing.assert_array_equal(a.reset(seed=7)[0], b.reset(seed=7)[0])
    assert not np.array_equal(a.reset(seed=8)[0], b.reset(seed=7)[0])


@pytest.mark.parametrize("actions", [np.array([0, 6]), np.array([0]), np.array([0.0, 1.0])])
def test_bad_actions_are_rejected(actions):
    envs = PuckWorldVectorEnv(2)
    envs.reset(seed=0)
    with pytest.raises(InputError, match="actions"):
        envs.step(actions)


def test_per_world_options_must_match_num_envs():
    setups, _ = _worlds(1, seed=0)
    with pytest.raises(InputError, match=r"options\.setups"):
        PuckWorldVectorEnv(2).reset(options={"setups": setups})


def test_render_gives_one_image_per_world():
    envs = PuckWorldVectorEnv(2, render_mode="rgb_array")
    envs.reset(seed=0)
    images = envs.render()
    assert len(images) == 2 and images[0].shape == (400, 600, 3) and images[0].dtype == np.uint8
