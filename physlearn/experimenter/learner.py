"""The experimenter's learner: the conditioned predictor, frozen, and one world inference per world it plays.

The learner is issue 19's (docs/conditioned.md): a setup-conditioned predictor whose world latent z is inferred
online by the learned observer (the posterior over the 3,645 setups with the model as the likelihood). By default
the observer also weighs clean two-puck collisions by their momentum balance (:mod:`physlearn.experimenter.collisions`),
without which a puck that feels no force never shows its mass. The network is frozen: nothing here trains it.

``method: segments`` is the perceiving learner instead (:class:`~physlearn.inference.segments.SegmentObserver`): the
same free step, scored through people's perceptual noise ``segments.sigma`` on the seen positions, over 30-frame
free-motion segments, as the ideal observer scores the simulator. Noise-free frames name a world from watching
alone (docs/experimenter.md), so the default learner leaves an experiment nothing to gain; through noise it does
not. ``collisions`` (the momentum balance of noise-free velocity changes) is ``method: observer``'s; the perceiving
learner reads collisions through its noise instead, with its own flag ``segments.collisions`` (velocities fitted to
the seen positions), and pucks held near others with ``segments.held`` (docs/perceiving.md).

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
from physlearn.inference.config import PERCEIVING_SIGMA, LearnedObserverConfig, SegmentConfig
from physlearn.inference.learned_observer import LearnedObserver
from physlearn.inference.segments import SegmentObserver
from physlearn.world.layout import PUCK_FIELDS

#: The learner's inference methods (module doc).
LEARNER_METHODS = ("observer", "segments")


@dataclass
class LearnerConfig:
    """The frozen learner whose inferred z the experimenter is curious about."""

    method: str = option(
        "observer",
        "observer: the learned observer on the noise-free frames; segments: the perceiving learner, the free step "
        "scored through perceptual noise segments.sigma (physlearn.inference.segments)",
        choices=LEARNER_METHODS,
    )
    checkpoint: str = option(
        "",
        "a conditioned predictor's checkpoint (physlearn predictor pretrain with model.relational.conditioned); "
        "empty: a fresh conditioned model with unit loss weights (the free step of observer.windows free uses no "
        "network weights)",
    )
    collisions: bool = option(
        True,
        "method observer: weigh clean two-puck collisions by their momentum balance (the masses of pucks without "
        "forces); segments ignores it (a perceiving learner does not see noise-free velocity changes: "
        "segments.collisions reads them through its noise)",
    )
    observer: LearnedObserverConfig = option(
        LearnedObserverConfig(), "method observer: the learned observer (the posterior over setups)"
    )
    segments: SegmentConfig = option(
        SegmentConfig(sigma=PERCEIVING_SIGMA),
        "method segments: the perceiving learner's noise (calibrated to people's passive judgements) and segments",
    )


@dataclass
class FrozenLearner:
    """The conditioned model and its loss weights, and how to make a world's inference over them."""

    model: torch.nn.Module
    weights: torch.Tensor
    config: LearnerConfig

    def inference(self) -> LearnedObserver | SegmentObserver:
        """A fresh inference for one world (at the prior)."""
        if self.config.method == "segments":
            return SegmentObserver(self.model, self.weights, self.config.segments)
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
        if config.method == "observer" and config.observer.windows != "free":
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
