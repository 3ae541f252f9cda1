"""RLlib (new API stack) trains PPO on the flat env through its vector entry point (README, "Using other RL
libraries"). The test extra brings RLlib's own dependencies (``ray[rllib]``), so CI runs this; an environment
installed without them skips it, naming the extra. About 60 s on the loaded 2-core machine, most of it RLlib's
start-up."""

from __future__ import annotations

import math

import pytest

pytest.importorskip("ray.rllib", reason="RLlib is not installed: pip install -e '.[test]' (or the [rllib] extra)")
from ray.rllib.algorithms.ppo import PPOConfig  # noqa: E402

from physlearn.envs.vector import PuckWorldVectorEnv  # noqa: E402
from physlearn.registration import FLAT_ENV_ID  # noqa: E402


def test_rllib_ppo_samples_the_batched_env_and_updates(ray_session):
    config = (
        PPOConfig()
        # "physlearn:<id>" makes every env runner import physlearn (which registers the id) before gym.make_vec
        .environment(f"physlearn:{FLAT_ENV_ID}", env_config={"max_actions": 50})
        .env_runners(
            num_env_runners=0,
            num_envs_per_env_runner=8,
            gym_env_vectorize_mode="vector_entry_point",
            rollout_fragment_length=32,
        )
        .training(train_batch_size_per_learner=256, minibatch_size=64, num_epochs=1)
    )
    algo = config.build_algo()
    try:
        assert isinstance(algo.env_runner.env.unwrapped, PuckWorldVectorEnv)  # one batched simulator, 8 worlds
        before = {k: v.copy() for k, v in algo.get_module().get_state().items()}
        result = algo.train()
        after = algo.get_module().get_state()
        assert result["env_runners"]["num_env_steps_sampled_lifetime"] >= 256
        assert any(not (before[k] == after[k]).all() for k in before)
        losses = _losses(result)
        assert losses and all(math.isfinite(float(v)) for v in losses)
    finally:
        algo.stop()


def _losses(result: dict) -> list:
    return [
        v
        for learner in result["learners"].values()
        if isinstance(learner, dict)
        for k, v in learner.items()
        if k.endswith("loss")
    ]
