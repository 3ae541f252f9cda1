"""The world predictor's reward for one env, a signal of :class:`~physlearn.envs.curiosity.CuriosityReward`.

:class:`PredictorReward` runs the very code the actor-learner uses (:mod:`physlearn.training.intrinsic`): the
action's 5 frames become 5 windows (``action_windows``), an :class:`~physlearn.training.intrinsic.OnlinePredictor`
trains on them and measures each one's loss before and after that update, and ``intrinsic_rewards`` turns those
into the ``loss`` or ``loss_drop`` reward. It lives here, in training, so the env wrapper below it imports nothing
of training.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from physlearn.models.lstm import WorldPredictor
from physlearn.training.intrinsic import IntrinsicConfig, OnlinePredictor, action_windows, intrinsic_rewards
from physlearn.world.constants import FRAMES_PER_ACTION

#: The predictor's reward kinds (``IntrinsicConfig.kind``): the separate framework's and the concurrent one's.
PREDICTOR_KINDS = ("loss", "loss_drop")
#: One action of one world, in the shapes the actor-learner's code takes: T = 1 action, M = 1 world, a transition
#: (its windows reach back into the frames before it, which belong to the same episode).
_ONE_TRANSITION = np.ones((1, 1), dtype=bool)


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
