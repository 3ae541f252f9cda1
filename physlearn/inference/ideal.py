"""The ideal observer (:mod:`physlearn.observer`: the simulator as the likelihood) behind the inference interface.

z is the posterior mean of the setups' latents; the judgements are the marginals' most probable answers (as
:func:`physlearn.observer.posterior.judge` gives them); ``uncertainty()`` is the posterior's entropy in nats.
"""

from __future__ import annotations

import numpy as np

from physlearn.inference.base import WorldJudgement
from physlearn.models.world_latent import all_latents
from physlearn.observer.config import ObserverConfig
from physlearn.observer.posterior import Posterior, entropy_of, judge, marginals_of


def posterior_judgement(log_post: np.ndarray, space) -> WorldJudgement:
    """The marginals' most probable answers of a log posterior over ``space``, with the marginals; of a posterior
    per perceiver (K, H), each perceiver's answers (:class:`~physlearn.inference.base.WorldJudgement`)."""
    if log_post.ndim > 1:
        forces, heavy = marginals_of(log_post, space)
        return WorldJudgement(forces.argmax(axis=-1), heavy.argmax(axis=-1), forces, heavy)
    judged = judge(log_post, space)
    return WorldJudgement(
        judged.force_answers, int(judged.heavy_marginal.argmax()), judged.force_marginals, judged.heavy_marginal
    )


def posterior_mean_latent(log_post: np.ndarray) -> np.ndarray:
    """The posterior mean (10,) of z over the 3,645 setups; over perceivers' posteriors (K, H), the mean of theirs."""
    means = np.exp(log_post) @ all_latents()
    return (means if means.ndim == 1 else means.mean(axis=0)).astype(np.float32)


class PosteriorReadings:
    """z, uncertainty and judgement read from a posterior over the 3,645 setups, for an inference that has
    ``log_probabilities()`` (the normalised log posterior, ``full_space`` order) and that ``space``."""

    space: list

    def log_probabilities(self) -> np.ndarray:
        raise NotImplementedError

    @property
    def z(self) -> np.ndarray:
        return posterior_mean_latent(self.log_probabilities())

    def uncertainty(self) -> float:
        """The posterior's entropy (nats)."""
        return entropy_of(self.log_probabilities())

    def judgement(self) -> WorldJudgement:
        return posterior_judgement(self.log_probabilities(), self.space)


class IdealObserverInference:
    """The ideal observer's posterior as a :class:`~physlearn.inference.base.WorldInference`."""

    def __init__(self, config: ObserverConfig | None = None):
        self.config = config or ObserverConfig()
        self.reset()

    def reset(self) -> None:
        self.posterior = Posterior(self.config)
        self.frames_seen = 0

    def observe(self, frames: np.ndarray) -> None:
        self.posterior.observe(frames)
        self.frames_seen = self.posterior.frames_seen

    @property
    def z(self) -> np.ndarray:
        return posterior_mean_latent(self.posterior.log_probabilities())

    def uncertainty(self) -> float:
        return self.posterior.entropy()

    def judgement(self) -> WorldJudgement:
        return posterior_judgement(self.posterior.log_probabilities(), self.posterior.space)
