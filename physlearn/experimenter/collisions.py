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
with forces.
"""

from __future__ import annotations

import numpy as np

from physlearn.inference.config import LearnedObserverConfig
from physlearn.inference.learned_observer import LearnedObserver
from physlearn.models.world_latent import MASSES, all_latents
from physlearn.world.constants import (
    CENTRE_X_MAX,
    CENTRE_X_MIN,
    CENTRE_Y_MAX,
    CENTRE_Y_MIN,
    DT,
    FREE_DAMPING,
    HELD_DAMPING,
    N_PUCKS,
    PUCK_RADIUS,
)
from physlearn.world.layout import HELD, POS, VEL, puck_view

#: Two pucks count as touching within this much of their radii's sum (Box2D's contact skin and a step's travel).
TOUCH_SLOP = 0.05
#: A puck counts as away from the walls beyond this of its free centre range.
WALL_CLEARANCE = 0.1
#: The smallest velocity change (m/s, the two pucks' together) a step must show to count as a collision.
MIN_IMPULSE = 0.05
#: The collision likelihood's scale (the misfit ``e`` is in [0, 1]): one clean collision moves the wrong
#: ratio's log-odds by 0.2 / (2 x 0.01) = 10 nats.
COLLISION_TEMPERATURE = 0.01

_PAIR_I, _PAIR_J = np.triu_indices(N_PUCKS, k=1)


def collision_steps(frames: np.ndarray, damped: np.ndarray) -> list[tuple[int, int, int, np.ndarray, np.ndarray]]:
    """The clean two-puck collisions between consecutive ``frames`` (T, 22): (step t (frame t-1 -> t), i, j,
    r_i, r_j) for each step where exactly one pair touches, both away from the walls, nothing held.
    ``damped`` (T, 4): the pucks moving with the held damping in the step to each frame."""
    out = []
    pucks = puck_view(frames)
    pos, vel = pucks[..., POS], pucks[..., VEL]
    held = frames[:, HELD].max(axis=1) > 0.5
    factor = np.where(damped, 1.0 - DT * HELD_DAMPING, 1.0 - DT * FREE_DAMPING)
    for t in range(1, len(frames)):
        if held[t - 1] or held[t]:
            continue
        gap = np.linalg.norm(pos[t, _PAIR_I] - pos[t, _PAIR_J], axis=-1)
        touching = np.flatnonzero(gap < 2 * PUCK_RADIUS + TOUCH_SLOP)
        if len(touching) != 1:
            continue
        i, j = int(_PAIR_I[touching[0]]), int(_PAIR_J[touching[0]])
        both = pos[t - 1 : t + 1, [i, j]]
        if (
            (both[..., 0] < CENTRE_X_MIN + WALL_CLEARANCE).any()
            or (both[..., 0] > CENTRE_X_MAX - WALL_CLEARANCE).any()
            or (both[..., 1] < CENTRE_Y_MIN + WALL_CLEARANCE).any()
            or (both[..., 1] > CENTRE_Y_MAX - WALL_CLEARANCE).any()
        ):
            continue
        r = vel[t, [i, j]] - factor[t, [i, j], None] * vel[t - 1, [i, j]]
        if np.linalg.norm(r, axis=-1).sum() < MIN_IMPULSE:
            continue
        out.append((t, i, j, r[0], r[1]))
    return out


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
        return log_like - np.logaddexp.reduce(log_like)
