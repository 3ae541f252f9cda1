"""The world predictor: LSTM(22 -> hidden), tanh, Linear(hidden -> 16), and its weighted loss.

*Additive* adds the network's output to the last input frame's puck values (it predicts the
change); *Direct* outputs the next frame's puck values themselves (dissertation section 3.2);
*relational* is the interaction network of :mod:`physlearn.models.relational` (also a change
predictor). :func:`build_predictor` makes the one a config names. A checkpoint stores the state
dict together with the loss weights of the training set, so a model and the loss it was trained
for travel together.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import torch
from torch import nn

from physlearn.config import config_from_dict, option
from physlearn.errors import InputError
from physlearn.models.relational import RelationalConfig, RelationalPredictor
from physlearn.world.constants import N_PUCKS
from physlearn.world.layout import FRAME_SIZE, PUCK_FIELDS, PUCK_STATE_SIZE, PUCKS

KINDS = ("additive", "direct", "relational")
CHECKPOINT_FORMAT = "physlearn.predictor"


@dataclass
class ModelConfig:
    """The predictor's architecture."""

    kind: str = option(
        "additive",
        "additive: LSTM predicting the change from the last input frame; direct: LSTM predicting the frame; "
        "relational: interaction network over the pucks predicting each one's change",
        choices=KINDS,
    )
    hidden: int = option(22, "LSTM hidden size (the dissertation's 22; additive and direct)", min=1, max=4096)
    zero_init_output: bool = option(
        False, "start the output layer at zero (an Additive model then starts as the infinite-inertia baseline)"
    )
    relational: RelationalConfig = option(RelationalConfig(), "the relational model's size (kind relational)")


class WorldPredictor(nn.Module):
    """Next frame's 16 puck values from the last 5 frames (B, 5, 22)."""

    def __init__(self, config: ModelConfig):
        super().__init__()
        self.config = config
        self.additive = config.kind == "additive"
        self.lstm = nn.LSTM(FRAME_SIZE, config.hidden, batch_first=True)
        self.out = nn.Linear(config.hidden, PUCK_STATE_SIZE)
        if config.zero_init_output:
            nn.init.zeros_(self.out.weight)
            nn.init.zeros_(self.out.bias)

    def fit_normalisation(self, inputs: torch.Tensor, targets: torch.Tensor) -> None:
        """Nothing to fit: the dissertation's LSTM works on raw values (the relational model fits its normalisers "
        "here)."""

    def forward(self, frames: torch.Tensor) -> torch.Tensor:
        hidden, _ = self.lstm(frames)
        y = self.out(torch.tanh(hidden[:, -1]))
        if self.additive:
            y = y + frames[:, -1, PUCKS]
        return y


Predictor = WorldPredictor | RelationalPredictor


def build_predictor(config: ModelConfig) -> Predictor:
    """The predictor ``config.kind`` names, freshly initialised."""
    return RelationalPredictor(config) if config.kind == "relational" else WorldPredictor(config)


def describe(config: ModelConfig) -> str:
    """The architecture in a few words, for messages."""
    if config.kind == "relational":
        return f"relational predictor of width {config.relational.width}"
    return f"{config.kind} predictor with hidden size {config.hidden}"


def weighted_loss(pred: torch.Tensor, target: torch.Tensor, weights: torch.Tensor, reduce: bool = True) -> torch.Tensor:
    """Squared error per puck element, mean over the 4 pucks per x, y, vx, vy, weighted sum.

    ``pred``/``target`` (B, 16) in puck-major order; ``weights`` (4,). ``reduce=False`` gives (B,).
    """
    sq = (pred - target).pow(2).reshape(-1, N_PUCKS, len(PUCK_FIELDS)).mean(dim=1)
    per_sample = sq @ weights.to(sq.dtype)
    return per_sample.mean() if reduce else per_sample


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
