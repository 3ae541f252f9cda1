"""The predictor's side of active learning: windows from played actions, online updates, intrinsic rewards.

Play arrives as chunks of T actions of M worlds, each action 5 frames (docs/architecture.md, the data flow). Every
new frame is one training sample for the predictor: its input is the 5 frames before it (which
reach back into the previous action), its target the frame itself. :class:`OnlinePredictor`
trains on minibatches of these samples and measures each sample's loss right before and right
after the update that uses it, so that every action still gets its own reward:

* *loss* (separate framework): ``lambda_r x`` mean loss over the action's 5 frames;
* *loss drop* (concurrent framework): ``lambda_r x`` mean over the 5 frames of (loss before the
  update - loss after it);

with ``lambda_r`` 1 while nothing is held and 1.5 while holding (dissertation 4.3.2).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import torch

from physlearn.config import option
from physlearn.data.windows import INPUT_FRAMES
from physlearn.devices import cpu_copy
from physlearn.envs.rewards import is_holding
from physlearn.models.lstm import WorldPredictor, weighted_loss
from physlearn.observer.config import ObserverConfig
from physlearn.world.constants import FRAMES_PER_ACTION
from physlearn.world.layout import PUCKS


@dataclass
class IntrinsicConfig:
    """How predictor losses become the agent's reward."""

    kind: str = option(
        "auto",
        "loss_drop (the concurrent framework, 5.2), loss (the separate framework, 5.1) or info_gain (the ideal "
        "observer's entropy drop); auto: the method's own",
        choices=("auto", "loss_drop", "loss", "info_gain"),
    )
    lambda_free: float = option(
        1.0, "lambda_r while nothing is held (the dissertation's 1; chapter 7 suggests >= 1e3 for loss_drop)", min=0.0
    )
    lambda_held: float = option(1.5, "lambda_r while a puck is held (the dissertation's 1.5)", min=0.0)
    extrinsic_weight: float = option(
        1.0,
        "weight of the catch + approach reward in a rewarded phase (1: the dissertation's sum; 0: curiosity only)",
        min=0.0,
    )
    info_gain_hypotheses: int = option(
        64,
        "info_gain: setups each world's posterior weighs, the true one included (a uniform sample; 0: all)",
        min=0,
        max=3645,
    )
    observer: ObserverConfig = option(ObserverConfig(), "info_gain: the ideal observer (segment, perceptual noise)")

    def info_gain_settings(self) -> dict:
        """What a rollout worker needs for the information gain (``rollout.make_info_gain``)."""
        return {"hypotheses": self.info_gain_hypotheses, **dataclasses.asdict(self.observer)}


def action_windows(
    previous: np.ndarray, frames: np.ndarray, transition: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Samples from T actions of M worlds: inputs (N, 5, 22), targets (N, 16) and their (t, m) action index (N, 2).

    ``previous`` (M, 5, 22) is every world's observation before the chunk, ``frames``
    (T, M, 5, 22) the frames of each action, ``transition`` (T, M) false where an action's frames
    start a new episode (its windows would reach into the last one), so it gives no samples.
    Samples are gathered from one (M, 5 (T + 1), 22) frame sequence per world, frame by frame.
    """
    n_actions, n_worlds = transition.shape
    sequence = np.concatenate([previous[None], frames], axis=0)  # (T + 1, M, 5, 22)
    sequence = sequence.transpose(1, 0, 2, 3).reshape(n_worlds, (n_actions + 1) * FRAMES_PER_ACTION, -1)
    t_index, m_index = np.nonzero(transition)
    # Frame f of action t sits at position 5 (t + 1) + f of its world's sequence.
    target_pos = (FRAMES_PER_ACTION * (t_index + 1))[:, None] + np.arange(FRAMES_PER_ACTION)
    target_pos = target_pos.reshape(-1)
    world = np.repeat(m_index, FRAMES_PER_ACTION)
    window = sequence[world[:, None], target_pos[:, None] + np.arange(-INPUT_FRAMES, 1)]
    owner = np.repeat(np.stack([t_index, m_index], axis=1), FRAMES_PER_ACTION, axis=0)
    return window[:, :INPUT_FRAMES], window[:, INPUT_FRAMES, PUCKS], owner


class OnlinePredictor:
    """A world predictor trained online on played frames, reporting each sample's loss before and after."""

    def __init__(
        self,
        model: WorldPredictor,
        loss_weights: torch.Tensor,
        lr: float,
        batch_size: int,
        seed: int = 0,
        device: torch.device | str = "cpu",
    ):
        #: Where the model and its updates live; samples arrive and losses leave as numpy on the CPU.
        self.device = torch.device(device)
        self.model = model.to(self.device)
        self.weights = loss_weights.float().to(self.device)
        # fused: one kernel for all parameters instead of a few per tensor (0.39 against 1.64 ms a step for the
        # relational model on one CPU thread, README "The relational predictor"); the same Adam update.
        self.optimizer = torch.optim.Adam(model.parameters(), lr=lr, fused=True)
        self.batch_size = batch_size
        self.rng = np.random.default_rng(seed)
        self.updates = 0
        self.samples_seen = 0

    @torch.inference_mode()
    def losses(self, inputs: np.ndarray, targets: np.ndarray, batch: int = 8192) -> np.ndarray:
        """Per-sample weighted loss (N,) of the current model, without training."""
        out = np.empty(len(inputs), dtype=np.float64)
        for start in range(0, len(inputs), batch):
            x, y = self._tensors(inputs[start : start + batch], targets[start : start + batch])
            out[start : start + batch] = weighted_loss(self.model(x), y, self.weights, reduce=False).cpu().numpy()
        return out

    def train(self, inputs: np.ndarray, targets: np.ndarray, measure: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """One pass over the samples in random minibatches; returns (loss before, loss after) per sample.

        Each minibatch's losses are measured with the model just before and just after the
        update that uses it. With ``measure=False`` the after-losses are not computed (NaN).
        """
        n = len(inputs)
        before = np.empty(n)
        after = np.full(n, np.nan)
        order = self.rng.permutation(n)
        for start in range(0, n, self.batch_size):
            idx = order[start : start + self.batch_size]
            x, y = self._tensors(inputs[idx], targets[idx])
            per_sample = weighted_loss(self.model(x), y, self.weights, reduce=False)
            before[idx] = per_sample.detach().cpu().numpy()
            self.optimizer.zero_grad(set_to_none=True)
            per_sample.mean().backward()
            self.optimizer.step()
            if measure:
                with torch.inference_mode():  # no autograd bookkeeping at all for the loss after the update
                    after[idx] = weighted_loss(self.model(x), y, self.weights, reduce=False).cpu().numpy()
            self.updates += 1
        self.samples_seen += n
        return before, after

    def _tensors(self, inputs: np.ndarray, targets: np.ndarray) -> tuple[torch.Tensor, torch.Tensor]:
        """A minibatch as float32 tensors on the learner's device."""
        x = torch.as_tensor(inputs, dtype=torch.float32, device=self.device)
        y = torch.as_tensor(targets, dtype=torch.float32, device=self.device)
        return x, y

    def get_state(self) -> dict:
        """Model, optimiser and loss weights as CPU copies (a checkpoint loads on either device)."""
        state = {"model": self.model.state_dict(), "optimizer": self.optimizer.state_dict()}
        return cpu_copy({**state, "loss_weights": self.weights})

    def set_state(self, state: dict) -> None:
        self.model.load_state_dict(state["model"])
        self.optimizer.load_state_dict(state["optimizer"])


def per_action_mean(values: np.ndarray, owner: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """Mean of per-sample ``values`` over each action's samples: (T, M), zero for actions without samples."""
    total = np.zeros(shape)
    count = np.zeros(shape)
    np.add.at(total, (owner[:, 0], owner[:, 1]), values)
    np.add.at(count, (owner[:, 0], owner[:, 1]), 1)
    return np.divide(total, count, out=np.zeros(shape), where=count > 0)


def intrinsic_rewards(
    config: IntrinsicConfig,
    before: np.ndarray,
    after: np.ndarray | None,
    owner: np.ndarray,
    frames: np.ndarray,
    info_gain: np.ndarray | None = None,
) -> np.ndarray:
    """The intrinsic reward (T, M) of every action from its samples' losses.

    ``frames`` (T, M, 5, 22) are the actions' frames.

    ``after`` (the losses after the update) is needed for ``loss_drop`` only; ``info_gain`` (T, M), the
    entropy drops the rollout worker measured (:class:`~physlearn.observer.play.InfoGain`), for ``info_gain`` only.
    """
    shape = frames.shape[:2]
    if config.kind == "info_gain":
        if info_gain is None:
            raise ValueError("info_gain needs the entropy drops the rollout workers measure")
        holding = is_holding(frames[:, :, 0])
        return info_gain * np.where(holding, config.lambda_held, config.lambda_free)
    if config.kind == "loss_drop":
        if after is None:
            raise ValueError("loss_drop needs each sample's loss after the update")
        signal = before - after
    else:
        signal = before
    mean = per_action_mean(signal, owner, shape)
    holding = is_holding(frames[:, :, 0])
    return mean * np.where(holding, config.lambda_held, config.lambda_free)
