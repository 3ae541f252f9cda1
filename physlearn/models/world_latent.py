"""The world latent z: a world's hidden properties as ten continuous numbers a predictor can read.

Why this form. A setup is six pair strengths G_p in {-3, 0, 3} and which puck (if any) weighs 2 kg instead of 1
(docs/world.md). The physics uses them in two ways, and z is chosen so that each enters as it does there:

* **Forces**: puck i's velocity changes each step by ``dt sum_j G_ij M_j d_ij / r_ij^3`` (``M_j`` the sender's body
  mass). So z holds one **force coefficient per pair**, ``s_p = G_p / 3`` (-1 repel, 0 none, +1 attract), and the
  conditioned model's inverse-square coefficient for the ordered pair (i, j) is exactly
  ``k_ij = dt 3 s_ij M_j`` (:func:`pair_coefficients`): with z true the force term is the world's own, with the
  sign and size a gradient on ``s`` can find.
* **Masses**: a collision's outcome depends on the two masses' ratio, a held puck's drag and a force's effect on
  the receiver on its own mass, and the sender's mass scales the force it exerts. Ratios are differences of
  logarithms, so z holds one **log2-mass per puck**, ``m_i = log2(nominal mass)`` (0 for 1 kg, 1 for 2 kg). The
  body mass is then ``PUCK_AREA 2^m`` (:func:`body_masses`).

Layout: ``z = [s_AB, s_AC, s_AD, s_BC, s_BD, s_CD, m_A, m_B, m_C, m_D]`` (:data:`FORCES`, :data:`MASSES`).

The prior mean (:func:`prior_mean`) is the mean of z over the uniform prior on the 3,645 setups: every ``s`` 0 (the
three strengths are equally likely) and every ``m`` 0.2 (each puck is the heavy one in one of the five choices).
A conditioned model given the prior mean predicts as if it did not know the world.

Judgements read from z (:func:`judgements_from_latent`): a pair attracts where ``s > 1/2``, repels where
``s < -1/2``, else none (the nearest of the three values); the heaviest puck is heavy where its ``m`` exceeds the
others' mean by more than 1/2, else "same". They are coded as :mod:`physlearn.observer.hypotheses` codes them
(force codes index ``STRENGTH_VALUES``, heavy codes ``HEAVY_CHOICES``), so they score like the ideal observer's.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache

import numpy as np
import torch

from physlearn.world.constants import DT, HEAVY_MASS, LIGHT_MASS, N_PUCKS, PUCK_AREA, STRENGTH_VALUES
from physlearn.world.setups import HEAVY_CHOICES, PAIRS, WorldSetup, all_setups

#: The largest pair strength: ``s = G / FORCE_SCALE`` lies in [-1, 1].
FORCE_SCALE = max(STRENGTH_VALUES)
#: Where z holds the six pair-force coefficients (in the setup's pair order AB, AC, ..., CD) and the four log2-masses.
FORCES = slice(0, len(PAIRS))
MASSES = slice(len(PAIRS), len(PAIRS) + N_PUCKS)
#: The size of z.
LATENT_SIZE = len(PAIRS) + N_PUCKS
#: A pair's coefficient beyond this (in size) reads as attract or repel; the midpoint between the values.
FORCE_THRESHOLD = 0.5
#: A puck is read as heavy when its log2-mass exceeds the others' mean by more than this (half of log2(2 / 1)).
HEAVY_THRESHOLD = 0.5 * float(np.log2(HEAVY_MASS / LIGHT_MASS))


def setup_latent(setup: WorldSetup) -> np.ndarray:
    """A setup's true z (10,) as float32."""
    z = np.zeros(LATENT_SIZE, dtype=np.float32)
    z[FORCES] = np.asarray(setup.strengths) / FORCE_SCALE
    z[MASSES] = np.log2(setup.nominal_masses / LIGHT_MASS)
    return z


def setup_latents(setups: Sequence[WorldSetup]) -> np.ndarray:
    """True z (N, 10) of each setup."""
    return np.stack([setup_latent(s) for s in setups]) if setups else np.zeros((0, LATENT_SIZE), np.float32)


@lru_cache(maxsize=1)
def _all_latents() -> np.ndarray:
    latents = setup_latents(list(all_setups()))
    latents.setflags(write=False)
    return latents


def all_latents() -> np.ndarray:
    """z (3645, 10) of every setup, in :func:`physlearn.world.setups.all_setups` order (the observer's)."""
    return _all_latents()


def prior_mean() -> np.ndarray:
    """The mean z (10,) under the uniform prior over the 3,645 setups: forces 0, log2-masses 0.2."""
    return all_latents().mean(axis=0).astype(np.float32)


def body_masses(z: torch.Tensor) -> torch.Tensor:
    """The body masses (..., 4) z's log2-masses give (Box2D's mass: nominal mass times the disc's area)."""
    return PUCK_AREA * LIGHT_MASS * torch.exp2(z[..., MASSES])


def pair_coefficients(z: torch.Tensor, edges: Sequence[tuple[int, int]], pair_of_edge: torch.Tensor) -> torch.Tensor:
    """The inverse-square coefficient ``k_ij = dt 3 s_ij M_j`` (..., E) of each ordered pair (receiver i, sender j).

    With z true, ``k_ij d/r^3`` summed over senders is the world's velocity change from the pair forces in one step
    (:func:`physlearn.world.forces.pair_accelerations` times dt), before damping.
    """
    senders = torch.tensor([j for _, j in edges], device=z.device)
    strengths = FORCE_SCALE * z[..., FORCES][..., pair_of_edge.to(z.device)]
    return DT * strengths * body_masses(z)[..., senders]


def judgements_from_latent(z: np.ndarray) -> tuple[np.ndarray, int]:
    """Force codes (6,) and the heavy code that z (10,) reads as (codes as in :mod:`physlearn.observer.hypotheses`)."""
    z = np.asarray(z, dtype=np.float64)
    s = z[FORCES]
    values = np.where(s > FORCE_THRESHOLD, 1.0, np.where(s < -FORCE_THRESHOLD, -1.0, 0.0)) * FORCE_SCALE
    force_codes = np.array([STRENGTH_VALUES.index(float(v)) for v in values])
    masses = z[MASSES]
    heaviest = int(masses.argmax())
    others = np.delete(masses, heaviest).mean()
    heavy = heaviest if masses[heaviest] - others > HEAVY_THRESHOLD else HEAVY_CHOICES.index("same")
    return force_codes, heavy


__all__ = [
    "FORCES",
    "LATENT_SIZE",
    "MASSES",
    "all_latents",
    "body_masses",
    "judgements_from_latent",
    "pair_coefficients",
    "prior_mean",
    "setup_latent",
    "setup_latents",
]
