"""The dissertation's world predictor: LSTM(22 -> hidden), tanh, Linear(hidden -> 16), and its weighted loss.

*Additive* adds the network's output to the last input frame's puck values (it predicts the
change); *Direct* outputs the next frame's puck values themselves (dissertation section 3.2).
The relational model is :mod:`physlearn.models.relational`; :mod:`physlearn.models.factory` makes
the one a config names and reads and writes checkpoints.
"""

from __future__ import annotations

import torch
from torch import nn

from physlearn.models.config import ModelConfig
from physlearn.world.constants import N_PUCKS
from physlearn.world.layout import FRAME_SIZE, PUCK_FIELDS, PUCK_STATE_SIZE, PUCKS

__all__ = ["ModelConfig", "WorldPredictor", "weighted_loss"]  # ModelConfig: its home before models/config.py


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


def weighted_loss(pred: torch.Tensor, target: torch.Tensor, weights: torch.Tensor, reduce: bool = True) -> torch.Tensor:
    """Squared error per puck element, mean over the 4 pucks per x, y, vx, vy, weighted sum.

    ``pred``/``target`` (B, 16) in puck-major order; ``weights`` (4,). ``reduce=False`` gives (B,).
    """
    sq = (pred - target).pow(2).reshape(-1, N_PUCKS, len(PUCK_FIELDS)).mean(dim=1)
    per_sample = sq @ weights.to(sq.dtype)
    return per_sample.mean() if reduce else per_sample
