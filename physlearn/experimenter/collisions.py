"""What a collision between two pucks says about their masses: the learner's momentum balance.

The learned observer's default likelihood scores free-motion windows only (:mod:`physlearn.inference.likelihood`),
so a puck that feels no force never shows its mass there: docs/conditioned.md's one mass miss. A collision shows
it. In the step where pucks i and j touch (and nothing else: no wall, no third puck, neither held), the contact
impulse is equal and opposite on the two, so with each puck's velocity change beyond its damped free motion,
``r = v' - damping v``, momentum balances: ``M_i r_i + M_j r_j = 0``. Under a setup with log2-masses ``m`` the
balance's misfit, normalised so that it does not grow with the impulse,

    e = |2^m_i r_i + 2^m_j r_j|^2 / (|2^m_i r_i|^2 + |2^m_j r_j|^2),

is 0 for the true mass ratio, 1/5 for equal masses where one puck is twice the other, 9/17 for the ratio the
wrong way round; ``log p(frames | setup) -= e / (2 temperature)`` per collision step. This is a physics law the
learner is given, as its free step is (the network does not enter), and it ignores the pair forces' small
share of the step's change (``dt a``, below a thousandth of a collision's), so it is an approximation in a world
with forces. The clean collisions are found by :func:`physlearn.inference.collisions.collision_steps`, which the
perceiving learner shares (it reads them through noise instead).
"""

from __future__ import annotations

import numpy as np

from physlearn.inference.collisions import collision_steps
from physlearn.inference.config import LearnedObserverConfig
from physlearn.inference.learned_observer import LearnedObserver
from physlearn.models.world_latent import MASSES, all_latents
from physlearn.observer.posterior import normalised

#: The collision likelihood's scale (the misfit ``e`` is in [0, 1]): one clean collision moves the wrong
#: ratio's log-odds by 0.2 / (2 x 0.01) = 10 nats.
COLLISION_TEMPERATURE = 0.01


def momentum_misfit(i: int, j: int, r_i: np.ndarray, r_j: np.ndarray, log2_masses: np.ndarray) -> np.ndarray:
    """The normalised momentum misfit ``e`` (H,) of one collision under each of H setups' log2-masses (H, 4)."""
    w_i, w_j = 2.0 ** log2_masses[:, i, None], 2.0 ** log2_masses[:, j, None]
    balance = w_i * r_i + w_j * r_j
    scale = (w_i * r_i) ** 2 + (w_j * r_j) ** 2
    return (balance**2).sum(axis=1) / np.maximum(scale.sum(axis=1), 1e-12)


class CollisionObserver(LearnedObserver):
    """The learned observer with the collisions' evidence added: free-motion windows by the free step (as it is),
    clean two-puck collisions by the momentum balance (module doc)."""

    def __init__(self, model, weights, config: LearnedObserverConfig | None = None):
        self.log2_masses = all_latents()[:, MASSES].astype(np.float64)
        super().__init__(model, weights, config)

    def reset(self) -> None:
        super().reset()
        #: Per setup, the collisions' summed misfit so far.
        self.collision_sum = np.zeros(len(self.log2_masses))
        self.collisions_seen = 0

    def observe(self, frames: np.ndarray) -> None:
        before = len(self.history)
        super().observe(frames)
        first = max(before - 1, 0)  # the step from the last frame seen before into the new ones
        steps = collision_steps(
            self.history.frames[first:],
            self.history.held_so_far[np.maximum(np.arange(first, len(self.history)) - 1, 0)],
        )
        for _, i, j, r_i, r_j in steps:
            self.collision_sum += momentum_misfit(i, j, r_i, r_j, self.log2_masses)
            self.collisions_seen += 1

    def log_probabilities(self) -> np.ndarray:
        log_like = -self.loss_sum / (2.0 * self.config.temperature) - self.collision_sum / (2.0 * COLLISION_TEMPERATURE)
        return normalised(log_like)
