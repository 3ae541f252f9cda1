"""The experimenter's learner: the conditioned predictor, frozen, and one world inference per world it plays.

The learner is issue 19's (docs/conditioned.md): a setup-conditioned predictor whose world latent z is inferred
online by the learned observer (the posterior over the 3,645 setups with the model as the likelihood). By default
the observer also weighs clean two-puck collisions by their momentum balance (:mod:`physlearn.experimenter.collisions`),
without which a puck that feels no force never shows its mass. The network is frozen: nothing here trains it.

``checkpoint`` empty: a fresh conditioned model with unit loss weights (x, y, vx and vy weigh the same). The free
step (``observer.windows: free``, the default) uses no network weights, so the only difference from a trained
checkpoint's learner is its loss weights, which a checkpoint takes from its data (measured: with unit weights
the two posteriors are equal to the last digit). Other window kinds need a trained checkpoint and are refused
without one.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from physlearn.config import option
from physlearn.errors import InputError
from physlearn.experimenter.collisions import CollisionObserver
from physlearn.inference.config import LearnedObserverConfig
from physlearn.inference.learned_observer import LearnedObserver
from physlearn.world.layout import PUCK_FIELDS


@dataclass
class LearnerConfig:
    """The frozen learner whose inferred z the experimenter is curious about."""

    checkpoint: str = option(
        "",
        "a conditioned predictor's checkpoint (physlearn predictor pretrain with model.relational.conditioned); "
        "empty: a fresh conditioned model with unit loss weights (the free step of observer.windows free uses no "
        "network weights)",
    )
    collisions: bool = option(
        True, "weigh clean two-puck collisions by their momentum balance (the masses of pucks without forces)"
    )
    observer: LearnedObserverConfig = option(
        LearnedObserverConfig(), "the learned observer (the posterior over setups)"
    )


@dataclass
class FrozenLearner:
    """The conditioned model and its loss weights, and how to make a world's inference over them."""

    model: torch.nn.Module
    weights: torch.Tensor
    config: LearnerConfig

    def inference(self) -> LearnedObserver:
        """A fresh inference for one world (at the prior)."""
        kind = CollisionObserver if self.config.collisions else LearnedObserver
        return kind(self.model, self.weights, self.config.observer)


def load_learner(config: LearnerConfig) -> FrozenLearner:
    """The learner ``config`` names, its network frozen (eval mode, no gradients)."""
    if config.checkpoint:
        from physlearn.evaluation.predictor_table import load_predictor

        loaded = load_predictor(config.checkpoint)
        if not getattr(loaded.model, "conditioned", False):
            raise InputError(config.checkpoint, "is not a conditioned predictor (model.relational.conditioned)")
        model, weights = loaded.model, loaded.weights
    else:
        if config.observer.windows != "free":
            raise InputError(
                "learner.checkpoint", f"observer.windows={config.observer.windows} needs a trained conditioned model"
            )
        from physlearn.models.factory import ModelConfig, build_predictor
        from physlearn.models.relational import RelationalConfig

        model = build_predictor(ModelConfig(kind="relational", relational=RelationalConfig(conditioned=True)))
        weights = torch.ones(len(PUCK_FIELDS))
    model.eval()
    model.requires_grad_(False)
    return FrozenLearner(model, weights.float(), config)
