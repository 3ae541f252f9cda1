"""What identification is measured with: a trial's sampled windows, a conditioned model's loss on them at a given z,
and the world-specific headroom (the loss a simulator that does not know the setup makes, beyond the oracle's).

Below training and evaluation both: an active-learning unit measures its online identification with these
(:mod:`physlearn.training.world_identification`), as ``physlearn predictor identify`` does over held-out trials
(:mod:`physlearn.evaluation.identification`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from physlearn.data.windows import INPUT_FRAMES
from physlearn.models.factory import Predictor
from physlearn.models.lstm import weighted_loss
from physlearn.observer.hypotheses import full_space
from physlearn.observer.replay import HypothesisWorlds
from physlearn.world.layout import PUCKS
from physlearn.world.setups import WorldSetup

#: Frames of a world after which identification is measured (Bramley's trials are 1,800 frames, 45 s).
FRAME_CHECKPOINTS = (30, 60, 120, 240, 600, 1800)


@dataclass
class TrialWindows:
    """A trial's sampled windows: inputs (W, 5, 22) and targets (W, 16) as tensors."""

    inputs: torch.Tensor
    targets: torch.Tensor

    @classmethod
    def sample(cls, frames: np.ndarray, windows: int, seed: int) -> TrialWindows:
        starts = np.arange(len(frames) - INPUT_FRAMES)
        if windows and windows < len(starts):
            starts = np.sort(np.random.default_rng(seed).choice(starts, windows, replace=False))
        window = frames[starts[:, None] + np.arange(INPUT_FRAMES + 1)]
        return cls(torch.from_numpy(window[:, :INPUT_FRAMES].copy()), torch.from_numpy(window[:, -1, PUCKS].copy()))


def model_loss(model: Predictor, weights: torch.Tensor, windows: TrialWindows, z: np.ndarray) -> float:
    """The model's mean weighted loss (as it predicts: eval mode) on ``windows`` with world ``z``."""
    was_training = model.training
    model.eval()
    try:
        with torch.no_grad():
            pred = model(windows.inputs, torch.from_numpy(np.asarray(z, dtype=np.float32)))
    finally:
        model.train(was_training)
    return float(weighted_loss(pred, windows.targets, weights))


def headroom(frames: np.ndarray, setup: WorldSetup, windows: int, weights: torch.Tensor, seed: int) -> dict[str, float]:
    """Prior-mixture and oracle one-step losses on ``windows`` sampled windows of a trial, and their difference
    (:func:`headroom_of_states`)."""
    starts = np.arange(INPUT_FRAMES - 1, len(frames) - 1)
    if windows and windows < len(starts):
        starts = np.sort(np.random.default_rng(seed).choice(starts, windows, replace=False))
    return headroom_of_states(frames[starts], frames[starts + 1][:, PUCKS], setup, weights)


def headroom_of_states(
    states: np.ndarray, targets: np.ndarray, setup: WorldSetup, weights: torch.Tensor
) -> dict[str, float]:
    """Prior-mixture and oracle one-step losses from ``states`` (W, 22), each window's last input frame, to
    ``targets`` (W, 16), the next frame's pucks; and their difference, the world-specific headroom.

    Each state is replayed one frame under all 3,645 setups (:class:`~physlearn.observer.replay.HypothesisWorlds`);
    the mixture predicts the mean of their next pucks, the oracle the true setup's.
    """
    space = full_space()
    worlds = HypothesisWorlds(space)
    truth = space.index(setup)
    mixture, oracle = [], []
    for state in states:
        worlds.restart(np.asarray(state, dtype=np.float64), first=True)  # the state, and the held puck's drag after it
        worlds.forget_contacts()
        worlds.physics_step()
        pucks = np.concatenate([worlds.pos, worlds.vel], axis=-1).reshape(len(space), -1)  # (H, 16): x, y, vx, vy
        mixture.append(pucks.mean(axis=0))
        oracle.append(pucks[truth])
    target = torch.tensor(np.asarray(targets), dtype=torch.float32)
    mixture_loss = float(weighted_loss(torch.tensor(np.array(mixture), dtype=torch.float32), target, weights))
    oracle_loss = float(weighted_loss(torch.tensor(np.array(oracle), dtype=torch.float32), target, weights))
    return {"prior_mixture": mixture_loss, "oracle": oracle_loss, "headroom": mixture_loss - oracle_loss}
