"""``physlearn/PuckWorld-v0``: one pucks world as a gymnasium env.

An observation is the last 5 frames (5, 22) float32; an action (Discrete(6)) runs 5 frames.
``reset`` returns the 5 opening frames (cursor resting at (3, 2), nothing held). The reward is
the extrinsic catch + approach reward (:mod:`physlearn.envs.rewards`) plus whatever an optional
``intrinsic_reward`` hook returns, so curiosity rewards plug in without subclassing.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

from physlearn.envs.episodes import (
    DEFAULT_MAX_ACTIONS,
    OBS_DTYPE,
    EpisodeBatch,
    WorldChooser,
    action_space,
    as_setup,
    as_start,
    observation_space,
)
from physlearn.errors import InputError
from physlearn.viz.render import DEFAULT_HEIGHT, DEFAULT_WIDTH, render_frame
from physlearn.world.constants import FPS, FRAMES_PER_ACTION
from physlearn.world.setups import WorldSetup

#: ``intrinsic_reward(prev_obs, action, obs, info) -> float``; ``info`` already holds the extrinsic parts.
IntrinsicReward = Callable[[np.ndarray, int, np.ndarray, dict[str, Any]], float]
RESET_OPTIONS = ("setup", "start")
RENDER_FPS = FPS // FRAMES_PER_ACTION


def check_render_mode(render_mode: str | None, modes: list[str]) -> None:
    """A render mode the env offers, or None; anything else is an :class:`InputError`."""
    if render_mode is not None and render_mode not in modes:
        raise InputError("render_mode", f"{render_mode!r} is not one of {modes} or None")


def check_options(options: dict[str, Any] | None, allowed: tuple[str, ...]) -> dict[str, Any]:
    """Reset options as a dict; an unknown key is an :class:`InputError` listing the allowed ones."""
    options = dict(options or {})
    unknown = sorted(set(options) - set(allowed))
    if unknown:
        raise InputError(f"options.{unknown[0]}", f"unknown reset option (allowed: {', '.join(allowed)})")
    return options


class PuckWorldEnv(gym.Env[np.ndarray, np.int64]):
    """One pucks world; see the module doc.

    Args:
        render_mode: ``None`` or ``"rgb_array"`` (a top view, ``render_size`` pixels).
        end_on_catch: terminate the episode on the action that grabs a puck (catch pre-training).
        max_actions: truncate after this many actions; ``None`` never truncates. The default,
            360, is one 1800-frame trial.
        intrinsic_reward: ``f(prev_obs, action, obs, info) -> float`` added to the extrinsic
            reward each step; ``info`` carries ``extrinsic_reward``, ``caught``, ``held`` and
            ``setup``. Its value is reported as ``info["intrinsic_reward"]``.
        setup: fix every episode's world setup (a :class:`WorldSetup` or its list form);
            ``None`` draws a random one per episode (``reset(options={"setup": ...})`` overrides).
        with_forces: random setups have pair forces (``False``: all strengths zero).
        render_size: (width, height) of rendered images.
        show_heavy: draw the heavy puck with a thick rim (hidden information; off by default).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": RENDER_FPS}

    def __init__(
        self,
        render_mode: str | None = None,
        *,
        end_on_catch: bool = False,
        max_actions: int | None = DEFAULT_MAX_ACTIONS,
        intrinsic_reward: IntrinsicReward | None = None,
        setup: WorldSetup | list | None = None,
        with_forces: bool = True,
        render_size: tuple[int, int] = (DEFAULT_WIDTH, DEFAULT_HEIGHT),
        show_heavy: bool = False,
    ):
        check_render_mode(render_mode, self.metadata["render_modes"])
        self.render_mode = render_mode
        self.observation_space = observation_space()
        self.action_space = action_space()
        self.intrinsic_reward = intrinsic_reward
        self.render_size = render_size
        self.show_heavy = show_heavy
        self._chooser = WorldChooser(None if setup is None else as_setup(setup, "setup"), with_forces)
        self._end_on_catch = end_on_catch
        self._max_actions = max_actions
        self._episodes = EpisodeBatch(1, end_on_catch, max_actions)
        self._setup: WorldSetup | None = None
        self._obs: np.ndarray | None = None

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode; ``options`` may fix ``"setup"`` (list form) and ``"start"`` ({"pos", "vel"})."""
        super().reset(seed=seed)
        options = check_options(options, RESET_OPTIONS)
        setup = as_setup(options["setup"], "options.setup") if "setup" in options else None
        start = as_start(options["start"], "options.start") if "start" in options else None
        self._setup, start = self._chooser.choose(self.np_random, setup, start)
        # A fresh simulator per episode, so that a seeded reset cannot depend on the previous episode
        # (reset_worlds clears all a world keeps, but a new one makes that obvious). Building one world
        # costs well under a millisecond.
        self._episodes = EpisodeBatch(1, self._end_on_catch, self._max_actions)
        self._obs = self._episodes.begin([self._setup], [start])[0].astype(OBS_DTYPE)
        return self._obs.copy(), self._info(caught=False, extrinsic=0.0)

    def step(self, action: int | np.integer) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._obs is None:
            raise RuntimeError("call reset() before step()")
        if not self.action_space.contains(action):
            raise InputError("action", f"{action!r} is not an action id 0-{self.action_space.n - 1}")
        prev_obs = self._obs
        result = self._episodes.step(np.array([int(action)]))
        self._obs = result.obs[0].astype(OBS_DTYPE)
        extrinsic = float(result.extrinsic[0])
        info = self._info(caught=bool(result.caught[0]), extrinsic=extrinsic)
        reward = extrinsic
        if self.intrinsic_reward is not None:
            intrinsic = float(self.intrinsic_reward(prev_obs, int(action), self._obs, info))
            info["intrinsic_reward"] = intrinsic
            reward += intrinsic
        return self._obs.copy(), reward, bool(result.terminated[0]), bool(result.truncated[0]), info

    def _info(self, caught: bool, extrinsic: float) -> dict[str, Any]:
        assert self._setup is not None
        return {
            "setup": self._setup.to_list(),
            "held": int(self._episodes.held[0]),
            "caught": caught,
            "extrinsic_reward": extrinsic,
        }

    def render(self) -> np.ndarray | None:
        """The current (last) frame as an RGB image (H, W, 3) uint8 in ``rgb_array`` mode."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array'")
            return None
        if self._obs is None:
            raise RuntimeError("call reset() before render()")
        assert self._setup is not None
        heavy = self._setup.heavy if self.show_heavy else None
        return render_frame(self._episodes.obs[0, -1], *self.render_size, heavy=heavy)
