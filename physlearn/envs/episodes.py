"""What the single and the vector env share: spaces, choosing a world, and stepping episodes.

Both envs are thin layers over one :class:`~physlearn.world.simulator.BatchedWorlds`;
:class:`EpisodeBatch` keeps, for each of its worlds, the latest observation (the last 5
frames), the action count, and turns simulator frames into extrinsic rewards, terminations
and truncations with numpy over all worlds at once.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
from gymnasium import spaces

from physlearn.envs.rewards import extrinsic_reward
from physlearn.errors import InputError
from physlearn.world.constants import ARENA_HEIGHT, ARENA_WIDTH, FRAMES_PER_ACTION, OPENING_FRAMES, TRIAL_FRAMES
from physlearn.world.cursor import N_ACTIONS, Action
from physlearn.world.layout import CURSOR, FRAME_SIZE, HELD, POS, VEL, puck_view
from physlearn.world.setups import PAIRS, WorldSetup, random_setup
from physlearn.world.simulator import BatchedWorlds
from physlearn.world.start_states import StartState, sample_start

#: One 1800-frame trial after the opening: 360 actions of 5 frames.
DEFAULT_MAX_ACTIONS = TRIAL_FRAMES // FRAMES_PER_ACTION
OBS_DTYPE = np.float32
assert OPENING_FRAMES == FRAMES_PER_ACTION, "an observation is the opening or one action's frames"


def _frame_bounds() -> tuple[np.ndarray, np.ndarray]:
    """Per-column bounds of a frame: positions inside the arena, held flags in [0, 1], velocities free."""
    low = np.full(FRAME_SIZE, -np.inf)
    high = np.full(FRAME_SIZE, np.inf)
    low[CURSOR], high[CURSOR] = 0.0, (ARENA_WIDTH, ARENA_HEIGHT)
    low[HELD], high[HELD] = 0.0, 1.0
    low_pucks, high_pucks = puck_view(low), puck_view(high)
    low_pucks[:, POS], high_pucks[:, POS] = 0.0, (ARENA_WIDTH, ARENA_HEIGHT)
    low_pucks[:, VEL], high_pucks[:, VEL] = -np.inf, np.inf
    return low, high


def observation_space() -> spaces.Box:
    """The last 5 frames (5, 22) as float32."""
    low, high = _frame_bounds()
    shape = (FRAMES_PER_ACTION, FRAME_SIZE)
    return spaces.Box(np.broadcast_to(low, shape).astype(OBS_DTYPE), np.broadcast_to(high, shape).astype(OBS_DTYPE), dtype=OBS_DTYPE)


def action_space() -> spaces.Discrete:
    """The six actions of :class:`~physlearn.world.cursor.Action`."""
    return spaces.Discrete(N_ACTIONS)


def as_setup(value: Any, field: str) -> WorldSetup:
    """A :class:`WorldSetup` from itself or its list form ``[AB, AC, AD, BC, BD, CD, heavy]``."""
    return value if isinstance(value, WorldSetup) else WorldSetup.parse(value, field)


def as_start(value: Any, field: str) -> StartState:
    """A :class:`StartState` from itself or its dict form ``{"pos": ..., "vel": ...}``."""
    return value if isinstance(value, StartState) else StartState.parse(value, field)


def check_max_actions(max_actions: int | None) -> int | None:
    if max_actions is not None and (isinstance(max_actions, bool) or not isinstance(max_actions, (int, np.integer)) or max_actions < 1):
        raise InputError("max_actions", f"must be a positive integer or None, got {max_actions!r}")
    return max_actions


@dataclass(frozen=True)
class WorldChooser:
    """Picks each new episode's setup and start: fixed ones where given, else random from ``rng``."""

    setup: WorldSetup | None = None
    with_forces: bool = True

    def choose(self, rng: np.random.Generator, setup: WorldSetup | None = None, start: StartState | None = None) -> tuple[WorldSetup, StartState]:
        chosen = setup or self.setup or random_setup(rng, self.with_forces)
        return chosen, start or sample_start(rng)


@dataclass
class StepResult:
    """One action in every world of an :class:`EpisodeBatch`; arrays over worlds."""

    obs: np.ndarray
    extrinsic: np.ndarray
    caught: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray


class EpisodeBatch:
    """Episodes in ``n_worlds`` worlds of one batched simulator.

    ``obs`` (M, 5, 22) float64 holds each world's latest 5 frames. Resetting a world gives it a
    setup and start; the next :meth:`step` then runs NONE in it and its 5 frames are its opening.
    """

    def __init__(self, n_worlds: int, end_on_catch: bool = False, max_actions: int | None = DEFAULT_MAX_ACTIONS):
        self.n_worlds = n_worlds
        self.end_on_catch = bool(end_on_catch)
        self.max_actions = check_max_actions(max_actions)
        self.worlds = BatchedWorlds(n_worlds)
        self.obs = np.zeros((n_worlds, FRAMES_PER_ACTION, FRAME_SIZE))
        self.n_actions = np.zeros(n_worlds, dtype=np.int64)
        #: Each world's setup in list form, kept up to date on resets so steps need no Python loop.
        self.setup_lists = np.empty((n_worlds, len(PAIRS) + 1), dtype=object)

    def reset_worlds(self, worlds: Sequence[int] | np.ndarray, setups: Sequence[WorldSetup], starts: Sequence[StartState]) -> None:
        """New setups and starts for ``worlds``; their action counts restart at zero."""
        worlds = np.asarray(worlds, dtype=int)
        self.worlds.reset_worlds(worlds, setups, starts)
        self.n_actions[worlds] = 0
        for m, setup in zip(worlds, setups):
            self.setup_lists[m] = setup.to_list()

    def opening(self) -> np.ndarray:
        """Run the opening in every world (all must have just been reset); returns ``obs``."""
        self.worlds.run_opening(self.obs)
        return self.obs

    def step(self, actions: np.ndarray) -> StepResult:
        """Run one action per world: rewards from the frames before and after, and episode ends."""
        start_frame = self.obs[:, -1].copy()
        self.worlds.step_action(actions, self.obs)
        reward, caught = extrinsic_reward(start_frame, self.obs[:, -1])
        self.n_actions += 1
        terminated = caught if self.end_on_catch else np.zeros(self.n_worlds, dtype=bool)
        if self.max_actions is None:
            truncated = np.zeros(self.n_worlds, dtype=bool)
        else:
            truncated = (self.n_actions >= self.max_actions) & ~terminated
        return StepResult(self.obs, reward, caught, terminated, truncated)

    @property
    def held(self) -> np.ndarray:
        """Each world's held puck index, or -1."""
        return self.worlds.held.copy()


def none_actions(n_worlds: int) -> np.ndarray:
    return np.full(n_worlds, int(Action.NONE), dtype=np.int64)

