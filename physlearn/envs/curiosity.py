"""Curiosity in any gymnasium loop on the PuckWorld env: the project's intrinsic rewards as a wrapper.

:class:`CuriosityReward` wraps ``physlearn/PuckWorld-v0`` (frames (5, 22), or the flat (110,) variant) and adds an
intrinsic reward to each step's reward, mixed as ``extrinsic_weight x reward + intrinsic_weight x intrinsic``::

    import gymnasium as gym
    import physlearn
    from physlearn.envs.curiosity import CuriosityReward
    from physlearn.training.predictor_reward import PredictorReward

    signal = PredictorReward.from_checkpoint("runs/main/pretrain/predictor/checkpoints/latest.pt", kind="loss_drop")
    env = CuriosityReward(gym.make("physlearn/PuckWorld-v0"), signal, extrinsic_weight=0.0)

Each step's ``info`` gains ``extrinsic_reward`` (the wrapped env's reward), ``intrinsic_reward`` (the signal's,
before ``intrinsic_weight``) and what the signal reports (the predictor's losses ``predictor_loss_before`` and
``predictor_loss_after``, means over the action's frames).

The reward comes from a *signal*: anything with a ``name`` that maps (the 5 frames before an action, the action's
5 frames) to a reward and a dict of info (:class:`IntrinsicSignal`).
:class:`~physlearn.training.predictor_reward.PredictorReward` is the world predictor's, in the training package
beside the very code the actor-learner uses (:mod:`physlearn.training.intrinsic`; this module, below training,
imports none of it): the action's 5 frames
become 5 windows (``action_windows``), an :class:`~physlearn.training.intrinsic.OnlinePredictor` trains on them and
measures each one's loss before and after that update, and ``intrinsic_rewards`` turns those into the ``loss``
(separate framework) or ``loss_drop`` (concurrent framework) reward, weighted by lambda_r (more while a puck is
held). Another kind of reward, such as the ideal observer's identification progress, is another signal class; the
wrapper, its mixing and its info keys stay as they are.
"""

from __future__ import annotations

from typing import Any, Protocol

import gymnasium as gym
import numpy as np

from physlearn.world.constants import FRAMES_PER_ACTION
from physlearn.world.layout import FRAME_SIZE


class IntrinsicSignal(Protocol):
    """One kind of intrinsic reward: what an action's frames earn, given the frames before it."""

    #: What the reward measures (reported as ``info["intrinsic_kind"]``).
    name: str

    def __call__(self, previous: np.ndarray, frames: np.ndarray) -> tuple[float, dict[str, float]]:
        """The reward of the action whose 5 frames (5, 22) follow ``previous`` (5, 22), and info to report."""
        ...


class CuriosityReward(gym.Wrapper):
    """A PuckWorld env whose reward is ``extrinsic_weight x`` its own plus ``intrinsic_weight x`` a signal's.

    Args:
        env: ``physlearn/PuckWorld-v0`` or ``physlearn/PuckWorldFlat-v0`` (any env whose observation is the last
            5 frames, flat or not).
        signal: the intrinsic reward (:class:`~physlearn.training.predictor_reward.PredictorReward`, or any
            :class:`IntrinsicSignal`).
        extrinsic_weight: weight of the wrapped env's reward (the catch + approach reward); 0: curiosity only.
        intrinsic_weight: weight of the signal's reward; 0 leaves the reward as the env's (the signal still runs,
            so a predictor keeps learning and its losses are still reported).
    """

    def __init__(
        self, env: gym.Env, signal: IntrinsicSignal, *, extrinsic_weight: float = 1.0, intrinsic_weight: float = 1.0
    ):
        super().__init__(env)
        self.signal = signal
        self.extrinsic_weight = float(extrinsic_weight)
        self.intrinsic_weight = float(intrinsic_weight)
        self._frames: np.ndarray | None = None

    @staticmethod
    def frames_of(observation: np.ndarray) -> np.ndarray:
        """The observation's 5 frames (5, 22), flat or not."""
        return np.asarray(observation, dtype=np.float32).reshape(FRAMES_PER_ACTION, FRAME_SIZE)

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        observation, info = self.env.reset(**kwargs)
        self._frames = self.frames_of(observation)
        return observation, info

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        if self._frames is None:
            raise RuntimeError("call reset() before step()")
        observation, extrinsic, terminated, truncated, info = self.env.step(action)
        frames = self.frames_of(observation)
        intrinsic, signal_info = self.signal(self._frames, frames)
        self._frames = frames
        info = {
            **info,
            **signal_info,
            "extrinsic_reward": float(extrinsic),
            "intrinsic_reward": intrinsic,
            "intrinsic_kind": self.signal.name,
        }
        reward = self.extrinsic_weight * float(extrinsic) + self.intrinsic_weight * intrinsic
        return observation, reward, terminated, truncated, info
