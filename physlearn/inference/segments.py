"""The learned observer through people's perceptual noise: free-step rollouts over segments, as the ideal observer.

The ideal observer (:mod:`physlearn.observer.posterior`) sees each puck position through Gaussian noise ``sigma``
(1.5 m, calibrated to people) and scores replays of every setup, restarted from the observed state every 30 frames.
A one-step likelihood under that noise would see nothing (a frame's force moves a puck by micrometres), so this
observer does what the ideal one does with the conditioned model's free step in place of the simulator: every
``segment_frames`` frames, from the exact frame (the observer's running estimate of the state, as the ideal
observer's replays start from the frames as given), it rolls out the free step with each of the 3,645 setups' z and
scores the predicted positions against the seen ones. With ``seen = frame + sigma eps`` the squared error splits
into the noise-free error and a term in the noise (:func:`physlearn.observer.posterior.log_posterior_from`), so the
evidence is kept as the same two sums the ideal observer keeps.

A segment starts at the first frame from which the motion is free and runs ``segment_frames`` frames or up to its
first window not in free motion (a contact or a held puck: the free step knows no collisions), so this observer
sees fewer frames than the ideal one, which replays contacts too. z is the posterior mean, the judgements the
marginals' most probable answers, ``uncertainty()`` the entropy in nats; the model's own world follows the posterior
mean.
"""

from __future__ import annotations

import numpy as np
import torch

from physlearn.data.windows import INPUT_FRAMES
from physlearn.inference.config import SegmentConfig
from physlearn.inference.history import FrameHistory
from physlearn.inference.ideal import PosteriorReadings
from physlearn.models.relational import RelationalPredictor
from physlearn.models.world_latent import all_latents
from physlearn.observer.hypotheses import full_space
from physlearn.observer.posterior import Evidence, log_posterior_from
from physlearn.world.layout import POS, PUCKS, puck_view


class SegmentObserver(PosteriorReadings):
    """The noisy-segment posterior over setups (:class:`~physlearn.inference.base.WorldInference`)."""

    def __init__(self, model: RelationalPredictor, weights: torch.Tensor, config: SegmentConfig | None = None):
        self.model = model
        self.config = config or SegmentConfig()
        self.space = full_space()
        self.latents = torch.from_numpy(all_latents().copy())
        self.reset()

    def reset(self) -> None:
        self.history = FrameHistory()
        self.frames_seen = 0
        self.rng = np.random.default_rng(self.config.seed)
        self.sq_error = np.zeros(len(self.space))
        self.noise_dot = np.zeros(len(self.space))
        self.frames_scored = 0
        #: The frame the next segment's rollouts start from (its last input frame).
        self.next_start = INPUT_FRAMES - 1
        self.model.set_world(None)

    def observe(self, frames: np.ndarray) -> None:
        self.history.append(frames)
        self.frames_seen = len(self.history)
        k, last = self.config.segment_frames, len(self.history) - 1
        while self.next_start < last:
            start = self.next_start
            free = self.history.free[start + 1 : min(start + k, last) + 1]
            if not free[0]:  # no rollout can start here: try the next frame
                self.next_start += 1
                continue
            if free.all() and len(free) < k:
                break  # free so far but not yet a whole segment: wait for the next frames
            scored = len(free) if free.all() else int(np.argmin(free))  # up to its first window not in free motion
            self._score(start, scored)
            self.next_start = start + scored
        self.model.set_world(torch.from_numpy(self.z))

    @torch.no_grad()
    def _score(self, start: int, k: int) -> None:
        """Roll every setup's free step ``k`` frames from frame ``start`` and add the seen positions' evidence."""
        window = torch.from_numpy(self.history.frames[start - INPUT_FRAMES + 1 : start + k + 1].copy())
        h = len(self.latents)
        seq = window.unsqueeze(0).repeat(h, 1, 1)
        damped = torch.from_numpy(self.history.damped(np.array([start + 1]))).repeat(h, 1)
        for step in range(k):
            seq[:, INPUT_FRAMES + step, PUCKS] = self.model.free_step(
                seq[:, step : step + INPUT_FRAMES], self.latents, damped
            )
        predicted = puck_view(seq[:, INPUT_FRAMES:])[..., POS].reshape(h, k, -1)
        truth = puck_view(window[INPUT_FRAMES:])[..., POS].reshape(1, k, -1)
        error = (predicted - truth).double().numpy()
        self.sq_error += (error**2).sum(axis=(1, 2))
        self.noise_dot += np.einsum("hkd,kd->h", error, self.rng.standard_normal(error.shape[1:]))
        self.frames_scored += k

    def log_probabilities(self) -> np.ndarray:
        """The normalised log posterior (3645,) over the setups (``full_space`` order)."""
        sigma = self.config.sigma
        return log_posterior_from(Evidence(self.sq_error, self.noise_dot, self.frames_scored), sigma, sigma)
