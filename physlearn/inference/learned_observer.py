"""The learned observer: the posterior over the 3,645 setups with the conditioned model as the likelihood.

Beside the ideal observer, which replays every setup in the simulator, this one asks the learned model: each
scored window's weighted one-step loss under every setup's z is a log-likelihood,

    log p(frames | setup) = -sum_windows loss(window; z_setup) / (2 temperature) + const,

with a uniform prior over the setups. Which windows are scored and how they are predicted is
``LearnedObserverConfig.windows`` (:mod:`physlearn.inference.likelihood`; by default the free-motion windows by
the conditioned model's free step with each setup's pair forces, which needs no network). It is incremental (each
window is scored once, as it completes) and batched (``chunk`` windows x 3,645 setups in one pass); ``stride``
scores every stride-th window, so a trial of 1,800 frames costs at most 360 x 3,645 predictions at the default 5.
z is the posterior mean of the setups' latents, the judgements the marginals' most probable answers,
``uncertainty()`` the entropy in nats; the model's own world follows the posterior mean.
"""

from __future__ import annotations

import numpy as np
import torch

from physlearn.inference.config import LearnedObserverConfig
from physlearn.inference.history import FrameHistory
from physlearn.inference.ideal import PosteriorReadings
from physlearn.inference.likelihood import predict, scored_targets
from physlearn.models.lstm import weighted_loss
from physlearn.models.relational import RelationalPredictor
from physlearn.models.world_latent import all_latents
from physlearn.observer.hypotheses import full_space
from physlearn.observer.posterior import normalised


class LearnedObserver(PosteriorReadings):
    """The model-likelihood posterior over setups (:class:`~physlearn.inference.base.WorldInference`)."""

    def __init__(self, model: RelationalPredictor, weights: torch.Tensor, config: LearnedObserverConfig | None = None):
        self.model = model
        self.weights = weights.float()
        self.config = config or LearnedObserverConfig()
        self.space = full_space()
        self.latents = torch.from_numpy(all_latents().copy())
        self.reset()

    def reset(self) -> None:
        self.history = FrameHistory()
        self.frames_seen = 0
        #: Per setup, the summed weighted loss of the windows scored so far.
        self.loss_sum = np.zeros(len(self.space))
        self.windows_scored = 0
        self.model.set_world(None)

    def observe(self, frames: np.ndarray) -> None:
        targets = self.history.append(frames)
        self.frames_seen = len(self.history)
        targets = scored_targets(self.history, targets[targets % self.config.stride == 0], self.config.windows)
        for k in range(0, len(targets), self.config.chunk):
            self._score(targets[k : k + self.config.chunk])
        self.model.set_world(torch.from_numpy(self.z))

    @torch.no_grad()
    def _score(self, targets: np.ndarray) -> None:
        x, y = self.history.windows(targets)
        n, h = len(targets), len(self.latents)
        inputs = torch.from_numpy(x).repeat_interleave(h, dim=0)  # window-major: (window k, setup m) at k h + m
        target = torch.from_numpy(y).repeat_interleave(h, dim=0)
        free = torch.from_numpy(self.history.free[targets]).repeat_interleave(h)
        damped = torch.from_numpy(self.history.damped(targets)).repeat_interleave(h, dim=0)
        pred = predict(self.model, inputs, self.latents.repeat(n, 1), free, self.config.windows, damped)
        losses = weighted_loss(pred, target, self.weights, reduce=False).reshape(n, h)
        self.loss_sum += losses.sum(dim=0).double().numpy()
        self.windows_scored += n

    def log_probabilities(self) -> np.ndarray:
        """The normalised log posterior (3645,) over the setups (``full_space`` order)."""
        log_like = -self.loss_sum / (2.0 * self.config.temperature)
        return normalised(log_like)
