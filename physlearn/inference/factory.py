"""The world inference a config names, built for a conditioned model.

Apart from :mod:`physlearn.inference.config` because it needs every inference kind, and the kinds import their
configs from there: a builder in the config module would make the two import each other.
"""

from __future__ import annotations

import torch

from physlearn.errors import InputError
from physlearn.inference.config import InferenceConfig
from physlearn.inference.gradient import GradientInference
from physlearn.inference.ideal import IdealObserverInference
from physlearn.inference.learned_observer import LearnedObserver
from physlearn.inference.segments import SegmentObserver
from physlearn.models.factory import Predictor

#: The version of the perceiving learner's reading code, recorded in the judge's read and experimenter training
#: stages (physlearn.judge): bump it when a change to how it reads frames (physlearn.inference.segments,
#: collisions.py) changes its readings without a config key, so stages read (or trained) the old way are refused.
READING_VERSION = 1


def build_inference(config: InferenceConfig, model: Predictor | None, weights: torch.Tensor | None):
    """The :class:`~physlearn.inference.base.WorldInference` ``config.method`` names, for a conditioned ``model``
    with its loss ``weights`` (the ideal observer needs neither)."""
    if config.method == "ideal":
        return IdealObserverInference(config.ideal)
    if model is None or not getattr(model, "conditioned", False):
        raise InputError(
            "inference.method", f"{config.method} needs a conditioned model (model.relational.conditioned)"
        )
    if config.adapt != "world" and config.method != "gradient":
        raise InputError("inference.adapt", f"{config.adapt} is for the gradient method only")
    if config.method == "gradient":
        return GradientInference(model, weights, config.gradient, adapt_network=config.adapt == "world+network")
    if config.method == "segments":
        return SegmentObserver(model, weights, config.segments)
    return LearnedObserver(model, weights, config.observer)
