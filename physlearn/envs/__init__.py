"""Gymnasium environments over the batched simulator, and the agent's extrinsic rewards.

Importing this package registers ``physlearn/PuckWorld-v0``::

    import gymnasium as gym
    import physlearn.envs  # registers the env

    env = gym.make("physlearn/PuckWorld-v0", end_on_catch=True)
    envs = gym.make_vec("physlearn/PuckWorld-v0", num_envs=64, vectorization_mode="vector_entry_point")

``gym.make("physlearn.envs:physlearn/PuckWorld-v0")`` imports it for you.
"""

from __future__ import annotations

import gymnasium

from physlearn.envs.puck_world import IntrinsicReward, PuckWorldEnv
from physlearn.envs.vector import BatchedIntrinsicReward, PuckWorldVectorEnv

ENV_ID = "physlearn/PuckWorld-v0"

if ENV_ID not in gymnasium.registry:
    gymnasium.register(
        id=ENV_ID,
        entry_point="physlearn.envs.puck_world:PuckWorldEnv",
        vector_entry_point="physlearn.envs.vector:PuckWorldVectorEnv",
    )

__all__ = ["ENV_ID", "BatchedIntrinsicReward", "IntrinsicReward", "PuckWorldEnv", "PuckWorldVectorEnv"]
