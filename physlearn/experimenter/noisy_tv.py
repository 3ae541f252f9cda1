"""The noisy-TV control (Burda et al. 2019): one puck gets a random impulse every frame.

Its motion is unpredictable by construction, so a reward for prediction error pays for watching or holding it for
ever, while a reward for progress on the world's hidden properties should learn that it teaches nothing.
:class:`NoisyTVWorlds` is the batched simulator with the kicks (seeded, and off unless a config turns them on, so
the reference world is untouched); :func:`noisy_tv_share` reports how much of an agent's play went to that puck.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from physlearn.config import option
from physlearn.world.constants import GRAB_RADIUS, N_PUCKS
from physlearn.world.layout import CURSOR, HELD, POS, puck_view
from physlearn.world.simulator import BatchedWorlds

#: The cursor counts as near the noisy puck within this many grab radii of its centre.
NEAR_GRAB_RADII = 4.0


@dataclass
class NoisyTVConfig:
    """The world variant with one puck kicked at random every frame (default off)."""

    puck: int = option(-1, "the kicked puck (0-3: A-D); -1: off, the reference world", min=-1, max=N_PUCKS - 1)
    impulse: float = option(0.3, "standard deviation (m/s) of each frame's velocity kick, per axis", min=0.0)
    seed: int = option(0, "seed of the kicks", min=0, max=2**32 - 1)

    @property
    def on(self) -> bool:
        return self.puck >= 0 and self.impulse > 0


class NoisyTVWorlds(BatchedWorlds):
    """The batched simulator with a Gaussian velocity kick on one puck of every world after each physics step."""

    def __init__(self, n_worlds: int, config: NoisyTVConfig):
        super().__init__(n_worlds)
        self.noisy_puck = config.puck
        self.impulse = config.impulse
        self.kicks = np.random.default_rng(config.seed)

    def physics_step(self, contact_solve: bool = True) -> None:
        super().physics_step(contact_solve)
        self.vel[:, self.noisy_puck] += self.kicks.normal(0.0, self.impulse, (self.n_worlds, 2))


def install(episode, config: NoisyTVConfig) -> None:
    """Give an :class:`~physlearn.envs.episodes.EpisodeBatch` (before its first ``begin``) the noisy-TV world, if
    ``config`` turns it on."""
    if config.on:
        episode.simulator = NoisyTVWorlds(episode.n_worlds, config)


def noisy_tv_share(frames: np.ndarray, puck: int) -> float:
    """The share of ``frames`` (T, 22) spent holding ``puck`` or with the cursor near it (NEAR_GRAB_RADII)."""
    frames = np.asarray(frames)
    holding = frames[:, HELD][:, puck] > 0.5
    distance = np.linalg.norm(puck_view(frames)[:, puck, POS] - frames[:, CURSOR], axis=-1)
    return float(np.mean(holding | (distance <= NEAR_GRAB_RADII * GRAB_RADIUS)))


def shares_by_agent(frames_by_agent: dict[str, list[np.ndarray]], puck: int) -> dict[str, float]:
    """Per agent, the noisy-TV share over all its trials' frames (each (T, 22))."""
    return {
        name: float(np.mean([noisy_tv_share(frames, puck) for frames in trials])) if trials else float("nan")
        for name, trials in frames_by_agent.items()
    }
