"""How world inference predicts a window under a z: the one place gradient inference and the learned observer share.

``windows`` (``GradientConfig.windows``, ``LearnedObserverConfig.windows``):

* ``free``: only windows in free motion (every puck away from walls and pucks and unheld) are scored, each by the
  world's free step with z's pair forces (:meth:`~physlearn.models.relational.RelationalPredictor.free_step`):
  exact under the true z, and the pair forces' whole effect, not hidden under the network's errors. Masses show
  there only through the forces they scale (``k_ij`` grows with the sender's mass).
* ``network``: every window, by the model (the network alone, torch's train mode: the free-motion rule would carry
  the last step's force on from the frames and hide z). Contacts show masses, but the network's own errors, which
  move with its z input, weigh on z as much as the physics.
* ``both``: free windows by the free step, the others by the network.
"""

from __future__ import annotations

import numpy as np
import torch

from physlearn.inference.history import FrameHistory
from physlearn.models.relational import RelationalPredictor


def scored_targets(history: FrameHistory, targets: np.ndarray, windows: str) -> np.ndarray:
    """The windows (their targets) among ``targets`` that ``windows`` scores."""
    return targets[history.free[targets]] if windows == "free" else targets


def predict(
    model: RelationalPredictor,
    inputs: torch.Tensor,
    z: torch.Tensor,
    free: torch.Tensor,
    windows: str,
    damped: torch.Tensor | None = None,
):
    """Predicted pucks (B, 16) of windows ``inputs`` (B, 5, 22) under z ((10,) or (B, 10)); ``free`` (B,) bool;
    ``damped`` (B, 4) bool the pucks with the held damping (:meth:`FrameHistory.damped`), for the free step."""
    if windows == "free":
        return model.free_step(inputs, z, damped)
    was_training = model.training
    model.train()  # the network alone (module doc)
    try:
        pred = model(inputs, z)
    finally:
        model.train(was_training)
    if windows == "both":
        pred = torch.where(free[:, None], model.free_step(inputs, z, damped), pred)
    return pred
