"""Measures the hidden world moves, beside the one-step test loss, on a world's held-out test set.

The one-step loss on all windows leaves little room for world-specific learning: in free flight the forces change a
one-frame loss by about 4e-5, and most of the loss sits in a few contact windows. So the active-learning curve also
records, at each evaluation:

* the **contact loss**: the loss on the test windows with a puck-puck contact, defined as two puck centres within
  :data:`CONTACT_DISTANCE` (2 x 0.25 + 0.01 m) of each other in any of the window's 6 frames (5 inputs and the
  target), held puck or not: collisions are where masses show;
* the **open-loop rollout error** at 30, 60 and 120 frames (metres; cursor and held columns from the data,
  :mod:`physlearn.models.open_loop`), from :data:`ROLLOUT_STARTS` fixed starts in the world's test trials: over
  many frames forces and masses add up;

and once per world the **oracle** (:class:`SimulatorOracle`): our simulator with the world's true setup, started
from each window's last input state, scored on the same windows and rollouts. The gap between a predictor and the
oracle is what is left to learn.

The free-flight windows (:func:`physlearn.training.world_test_set.free_flight`) exclude every window with a
frame-to-frame velocity jump above :data:`VELOCITY_JUMP` (a bounce inside a frame that the distance margin misses).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import torch

from physlearn.data.windows import INPUT_FRAMES, WindowedSamples
from physlearn.models.factory import Predictor
from physlearn.models.lstm import weighted_loss
from physlearn.models.open_loop import StepFn, open_loop, position_errors, rollout_starts, rollout_windows
from physlearn.models.oracle import ORACLE_WORLDS
from physlearn.world.constants import N_PUCKS, PUCK_RADIUS
from physlearn.world.layout import POS, PUCK_FIELDS, PUCKS, VEL, puck_view
from physlearn.world.setups import WorldSetup
from physlearn.world.simulator import BatchedWorlds
from physlearn.world.start_states import sample_start

#: Two puck centres at most this far apart (m) touch, with 1 cm to spare for the frame's discrete step.
CONTACT_DISTANCE = 2 * PUCK_RADIUS + 0.01
#: A frame-to-frame change of a puck's velocity above this (m/s) is a contact or bounce, not free flight.
VELOCITY_JUMP = 0.5
#: The rollout horizons (frames) of the curve's ``rollout_error_m`` column.
ROLLOUT_HORIZONS = (30, 60, 120)
#: Rollouts from the world's test trials scored at each evaluation.
ROLLOUT_STARTS = 256


def window_pucks(inputs: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """The pucks of a window's 6 frames, (B, 6, 4, 4): the 5 inputs then the target."""
    target = targets.reshape(len(targets), 1, N_PUCKS, len(PUCK_FIELDS))
    return np.concatenate([puck_view(inputs), target], axis=1)


def contact_windows(inputs: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """Which windows (B,) have two puck centres within :data:`CONTACT_DISTANCE` in any of their 6 frames."""
    pos = window_pucks(inputs, targets)[..., POS]
    i, j = np.triu_indices(N_PUCKS, 1)
    gaps = np.linalg.norm(pos[:, :, i] - pos[:, :, j], axis=-1)
    return (gaps <= CONTACT_DISTANCE).any(axis=(1, 2))


def velocity_jumps(inputs: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """Which windows (B,) have a puck whose velocity changes by more than :data:`VELOCITY_JUMP` between frames."""
    vel = window_pucks(inputs, targets)[..., VEL]
    return (np.linalg.norm(np.diff(vel, axis=1), axis=-1) > VELOCITY_JUMP).any(axis=(1, 2))


class SimulatorOracle:
    """Our simulator with a world's true setup as a one-step predictor: inputs (B, 5, 22) -> pucks (B, 16).

    Each window's last input frame sets the state (:meth:`BatchedWorlds.next_from_frames`); it is the best a
    predictor of this simulator's frames can do, short of the spin that frames do not record. The contact
    history (warm-start impulses) is cleared before every batch (:meth:`BatchedWorlds.forget_contacts`), so a
    window's answer does not depend on the windows simulated before it in its slot, nor on the batch width.
    """

    def __init__(self, setup: list[Any], n_worlds: int = ORACLE_WORLDS):
        self.worlds = BatchedWorlds(n_worlds)
        parsed = WorldSetup.parse(setup, "setup")
        rng = np.random.default_rng(0)  # the start states are overwritten by every call; any valid ones do
        self.worlds.reset_worlds(np.arange(n_worlds), [parsed] * n_worlds, [sample_start(rng) for _ in range(n_worlds)])

    def _padded(self, part: np.ndarray) -> np.ndarray:
        """``part`` (k <= M, ...) padded to the simulator's M worlds by repeating its last row."""
        m = self.worlds.n_worlds
        return np.concatenate([part, np.repeat(part[-1:], m - len(part), axis=0)]) if len(part) < m else part

    def __call__(self, inputs: torch.Tensor) -> torch.Tensor:
        last = inputs[:, -1].detach().cpu().numpy().astype(np.float64)
        out = np.empty((len(last), PUCKS.stop - PUCKS.start))
        m = self.worlds.n_worlds
        for k in range(0, len(last), m):
            part = last[k : k + m]
            self.worlds.forget_contacts()
            out[k : k + len(part)] = self.worlds.next_from_frames(self._padded(part))[: len(part), PUCKS]
        return torch.from_numpy(out).to(inputs.dtype)

    def rollout(self, window: np.ndarray, horizon: int) -> torch.Tensor:
        """Open-loop rollouts (S, horizon, 4, 4) simulated on from each window's last input state, the simulator
        keeping its own state (spin included) with the cursor and held puck from the data frame by frame."""
        out = np.empty((len(window), horizon, N_PUCKS, len(PUCK_FIELDS)))
        m = self.worlds.n_worlds
        for k in range(0, len(window), m):
            part = window[k : k + m].astype(np.float64)
            self.worlds.forget_contacts()
            for h in range(horizon):
                frame = self.worlds.next_from_frames(self._padded(part[:, INPUT_FRAMES - 1 + h]), keep_pucks=h > 0)
                out[k : k + len(part), h] = puck_view(frame[: len(part)])
        return torch.from_numpy(out)


def step_loss(
    step: StepFn, samples: WindowedSamples, index: np.ndarray, weights: torch.Tensor, batch: int = 4096
) -> float:
    """Mean weighted loss of a one-step predictor over the samples ``index`` (NaN for none)."""
    if len(index) == 0:
        return float("nan")
    total = 0.0
    with torch.no_grad():
        for k in range(0, len(index), batch):
            x, y = samples.batch(index[k : k + batch])
            total += float(weighted_loss(step(torch.from_numpy(x)), torch.from_numpy(y), weights, reduce=False).sum())
    return total / len(index)


def model_step(model: Predictor) -> StepFn:
    """The model as a one-step function in eval mode."""

    def step(inputs: torch.Tensor) -> torch.Tensor:
        model.eval()
        try:
            return model(inputs)
        finally:
            model.train()

    return step


class WorldMeasures:
    """The measures of one world's test set: its contact windows and fixed rollouts, scored for a model or the
    oracle."""

    def __init__(
        self,
        setup: list[Any],
        samples: WindowedSamples,
        index: np.ndarray,
        free_index: np.ndarray,
        weights: torch.Tensor,
        rollouts: int = ROLLOUT_STARTS,
        seed: int = 0,
    ):
        self.setup = list(setup)
        self.samples = samples
        self.index = index
        self.free_index = free_index
        self.weights = weights
        inputs, targets = samples.batch(index)
        self.contact_index = index[contact_windows(inputs, targets)]
        frames = samples.frames
        self.horizon = max(ROLLOUT_HORIZONS)
        self.rollouts = rollouts
        if rollouts and frames.shape[1] >= INPUT_FRAMES + self.horizon:
            trial, start = rollout_starts(frames.shape[0], frames.shape[1], rollouts, self.horizon, seed)
            self.window = rollout_windows(frames, trial, start, self.horizon)
        else:
            self.window = None

    def rollout_error(self, step: StepFn | None = None, oracle: SimulatorOracle | None = None) -> dict[str, float]:
        """Mean puck-centre error (m) at each horizon of ``step``'s open-loop rollouts (or the ``oracle``'s), keyed
        by the horizon as text; {} without rollouts."""
        if self.window is None:
            return {}
        predicted = oracle.rollout(self.window, self.horizon) if oracle else open_loop(step, self.window, self.horizon)
        errors = position_errors(predicted, self.window, ROLLOUT_HORIZONS)
        return {str(h): value for h, value in errors.items()}

    def of_model(self, model: Predictor) -> dict[str, Any]:
        """The contact loss and rollout errors of ``model`` (the curve's columns at one evaluation)."""
        step = model_step(model)
        return {
            "contact_loss": step_loss(step, self.samples, self.contact_index, self.weights),
            "rollout_error_m": self.rollout_error(step),
        }

    def oracle(self) -> dict[str, Any]:
        """The simulator with the true setup on the same windows and rollouts: one number per measure (``None``
        where the sample has no such window)."""
        oracle = SimulatorOracle(self.setup, max(1, min(ORACLE_WORLDS, len(self.index))))
        rollout_oracle = SimulatorOracle(self.setup, len(self.window)) if self.window is not None else None
        losses = {
            "test_loss": step_loss(oracle, self.samples, self.index, self.weights),
            "free_flight_loss": step_loss(oracle, self.samples, self.free_index, self.weights),
            "contact_loss": step_loss(oracle, self.samples, self.contact_index, self.weights),
        }
        return {
            **{key: None if math.isnan(value) else value for key, value in losses.items()},
            "rollout_error_m": self.rollout_error(oracle=rollout_oracle),
            "contact_windows": int(len(self.contact_index)),
            "free_flight_windows": int(len(self.free_index)),
            "test_windows": int(len(self.index)),
        }
