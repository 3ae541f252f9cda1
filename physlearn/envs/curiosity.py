"""Curiosity in any gymnasium loop on the PuckWorld env: the project's intrinsic rewards as a wrapper.

:class:`CuriosityReward` wraps ``physlearn/PuckWorld-v0`` (frames (5, 22), or the flat (110,) variant) and adds an
intrinsic reward to each step's reward, mixed as ``extrinsic_weight x reward + intrinsic_weight x intrinsic``::

    import gymnasium as gym
    import physlearn
    from physlearn.envs.curiosity import CuriosityReward, PredictorReward

    signal = PredictorReward.from_checkpoint("runs/main/pretrain/predictor/checkpoints/latest.pt", kind="loss_drop")
    env = CuriosityReward(gym.make("physlearn/PuckWorld-v0"), signal, extrinsic_weight=0.0)

Each step's ``info`` gains ``extrinsic_reward`` (the wrapped env's reward), ``intrinsic_reward`` (the signal's,
before ``intrinsic_weight``) and what the signal reports (the predictor's losses ``predictor_loss_before`` and
``predictor_loss_after``, means over the action's frames).

The reward comes from a *signal*: anything with a ``name`` that maps (the 5 frames before an action, the action's
5 frames) to a reward and a dict of info (:class:`IntrinsicSignal`). :class:`PredictorReward` is the world
predictor's, with the very code the actor-learner uses (:mod:`physlearn.training.intrinsic`): the action's 5 frames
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
import torch

from physlearn.models.predictor import WorldPredictor
from physlearn.training.intrinsic import IntrinsicConfig, OnlinePredictor, action_windows, intrinsic_rewards
from physlearn.world.constants import FRAMES_PER_ACTION
from physlearn.world.layout import FRAME_SIZE

#: The predictor's reward kinds (``IntrinsicConfig.kind``): the separate framework's and the concurrent one's.
PREDICTOR_KINDS = ("loss", "loss_drop")
#: One action of one world, in the shapes the actor-learner's code takes: T = 1 action, M = 1 world, a transition
#: (its windows reach back into the frames before it, which belong to the same episode).
_ONE_TRANSITION = np.ones((1, 1), dtype=bool)


class IntrinsicSignal(Protocol):
    """One kind of intrinsic reward: what an action's frames earn, given the frames before it."""

    #: What the reward measures (reported as ``info["intrinsic_kind"]``).
    name: str

    def __call__(self, previous: np.ndarray, frames: np.ndarray) -> tuple[float, dict[str, float]]:
        """The reward of the action whose 5 frames (5, 22) follow ``previous`` (5, 22), and info to report."""
        ...


class PredictorReward:
    """The world predictor's intrinsic reward (``loss`` or ``loss_drop``), learning online from every frame played.

    Args:
        predictor: the online predictor (its model, Adam optimiser and minibatch size); shared across envs, it
            learns from all of them, as the actor-learner's one predictor learns from all its worlds.
        kind: ``loss_drop`` (the loss before each update minus the loss after it: the concurrent framework) or
            ``loss`` (the loss before it: the separate framework).
        lambda_free, lambda_held: lambda_r while nothing is held and while a puck is held.
        learn: train the predictor on each action's frames; ``False`` keeps it frozen (``loss`` only: a frozen
            predictor has no update whose drop to measure).
    """

    def __init__(
        self,
        predictor: OnlinePredictor,
        kind: str = "loss_drop",
        *,
        lambda_free: float = 1.0,
        lambda_held: float = 1.5,
        learn: bool = True,
    ):
        if kind not in PREDICTOR_KINDS:
            raise ValueError(f"kind must be one of {PREDICTOR_KINDS}, got {kind!r}")
        if kind == "loss_drop" and not learn:
            raise ValueError("loss_drop needs a learning predictor: use kind='loss' for a frozen one")
        self.predictor = predictor
        self.name = kind
        self.learn = learn
        self.config = IntrinsicConfig(kind=kind, lambda_free=lambda_free, lambda_held=lambda_held)

    @classmethod
    def from_checkpoint(
        cls, path: str, kind: str = "loss_drop", *, lr: float = 3e-4, seed: int = 0, **kwargs: Any
    ) -> PredictorReward:
        """The reward of a pre-trained predictor (``physlearn predictor pretrain``, or ``physlearn run``'s
        ``runs/main/pretrain/predictor/checkpoints/latest.pt``), continued with Adam at ``lr``, one update per
        action on its 5 frames."""
        from physlearn.models.factory import model_from_checkpoint
        from physlearn.runs import load_checkpoint

        tensors, meta = load_checkpoint(path)
        model, weights = model_from_checkpoint(path, tensors, meta)
        return cls(OnlinePredictor(model.train(), weights, lr, FRAMES_PER_ACTION, seed=seed), kind, **kwargs)

    @classmethod
    def fresh(
        cls, model: WorldPredictor, kind: str = "loss_drop", *, lr: float = 1e-3, seed: int = 0, **kwargs: Any
    ) -> PredictorReward:
        """The reward of an untrained ``model``, the four loss weights equal (no data set to weigh them by), one
        update per action on its 5 frames."""
        weights = torch.full((4,), 0.25)
        return cls(OnlinePredictor(model, weights, lr, FRAMES_PER_ACTION, seed=seed), kind, **kwargs)

    def __call__(self, previous: np.ndarray, frames: np.ndarray) -> tuple[float, dict[str, float]]:
        action_frames = frames[None, None]  # (T = 1, M = 1, 5, 22)
        inputs, targets, owner = action_windows(previous[None], action_frames, _ONE_TRANSITION)
        if self.learn:
            before, after = self.predictor.train(inputs, targets, measure=self.name == "loss_drop")
        else:
            before, after = self.predictor.losses(inputs, targets), None
        reward = float(intrinsic_rewards(self.config, before, after, owner, action_frames)[0, 0])
        info = {"predictor_loss_before": float(before.mean())}
        if after is not None and not np.isnan(after).all():
            info["predictor_loss_after"] = float(after.mean())
        return reward, info


class CuriosityReward(gym.Wrapper):
    """A PuckWorld env whose reward is ``extrinsic_weight x`` its own plus ``intrinsic_weight x`` a signal's.

    Args:
        env: ``physlearn/PuckWorld-v0`` or ``physlearn/PuckWorldFlat-v0`` (any env whose observation is the last
            5 frames, flat or not).
        signal: the intrinsic reward (:class:`PredictorReward`, or any :class:`IntrinsicSignal`).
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
