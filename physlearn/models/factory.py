"""The world predictor a config names, built fresh or rebuilt from a checkpoint.

It sits above every model kind (:mod:`physlearn.models.lstm`'s LSTMs and the relational model), so the
models themselves never import one another. A checkpoint stores the state dict together with the loss
weights of the training set, so a model and the loss it was trained for travel together; its format name
stays ``physlearn.predictor`` so checkpoints written before this module existed still load.
"""

from __future__ import annotations

from typing import Any

import torch

from physlearn.config import config_from_dict
from physlearn.errors import InputError
from physlearn.models.config import KINDS, ModelConfig
from physlearn.models.lstm import WorldPredictor
from physlearn.models.relational import RelationalPredictor
from physlearn.world.layout import PUCK_FIELDS

__all__ = [
    "CHECKPOINT_FORMAT",
    "KINDS",
    "ModelConfig",
    "Predictor",
    "build_predictor",
    "checkpoint_tensors",
    "describe",
    "model_from_checkpoint",
]

CHECKPOINT_FORMAT = "physlearn.predictor"

Predictor = WorldPredictor | RelationalPredictor


def build_predictor(config: ModelConfig) -> Predictor:
    """The predictor ``config.kind`` names, freshly initialised."""
    return RelationalPredictor(config) if config.kind == "relational" else WorldPredictor(config)


def describe(config: ModelConfig) -> str:
    """The architecture in a few words, for messages."""
    if config.kind == "relational":
        return f"relational predictor of width {config.relational.width}"
    return f"{config.kind} predictor with hidden size {config.hidden}"


def checkpoint_tensors(
    model: Predictor, weights: torch.Tensor, optimizer: torch.optim.Optimizer | None = None
) -> dict[str, Any]:
    tensors: dict[str, Any] = {"model": model.state_dict(), "loss_weights": weights.detach().clone()}
    if optimizer is not None:
        tensors["optimizer"] = optimizer.state_dict()
    return tensors


def model_from_checkpoint(path: str, tensors: dict[str, Any], meta: dict[str, Any]) -> tuple[Predictor, torch.Tensor]:
    """Rebuild a predictor and its loss weights; another kind of checkpoint raises InputError naming ``path``."""

    if meta.get("format") != CHECKPOINT_FORMAT:
        if "format" in meta:
            kind = f"a checkpoint of {meta['format']!r}"
        elif "network" in tensors:
            kind = "an RQN agent's checkpoint (agent pretrain-catch, train)"
        else:
            kind = "a checkpoint without a format"
        raise InputError(str(path), f"is {kind}, not a world predictor ({CHECKPOINT_FORMAT!r})")
    if "model" not in tensors or "loss_weights" not in tensors or "model" not in meta:
        raise InputError(str(path), "world predictor checkpoint lacks its model state or loss weights")
    try:
        config = config_from_dict(ModelConfig, meta["model"])
    except InputError as exc:
        raise InputError(str(path), f"bad model config in checkpoint ({exc})") from None
    model = build_predictor(config)
    try:
        model.load_state_dict(tensors["model"])
    except (RuntimeError, KeyError, TypeError) as exc:
        first = str(exc).strip().splitlines()
        detail = first[1].strip() if len(first) > 1 else (first[0] if first else type(exc).__name__)
        raise InputError(str(path), f"weights do not fit a {describe(config)} ({detail})") from None
    weights = tensors["loss_weights"]
    if not isinstance(weights, torch.Tensor) or weights.shape != (len(PUCK_FIELDS),):
        raise InputError(str(path), "loss weights must be 4 numbers (x, y, vx, vy)")
    return model, weights.float()
