"""The episode engine: every loop that steps an agent through the simulator goes through :class:`EpisodeBatch`.

Rollout workers (:mod:`physlearn.distributed.workers`), catch evaluation
(:mod:`physlearn.evaluation.catch`), the comparison's video (:func:`record_frames`) and both
gymnasium envs step worlds here, so there is one opening, one episode end and one reward path.
An :class:`EpisodeBatch` holds M worlds of one :class:`~physlearn.world.simulator.BatchedWorlds`
and, per world, the latest observation (the last 5 frames), the episode's action count and its
setup; each :meth:`EpisodeBatch.step` turns the simulator's frames into extrinsic rewards,
catches, terminations and truncations with numpy over all worlds at once.

**Opening**: :meth:`EpisodeBatch.begin` gives every world a setup and start and runs its 5
opening frames (one NONE action, cursor resting at (3, 2)). **Episode end**: a catch terminates
(with ``end_on_catch``), ``max_actions`` actions truncate. Then, with ``autoreset`` (gymnasium's
next-step mode), the world's next step ignores its action, draws a new setup and start from the
:class:`WorldChooser` and runs its opening NONE action: that step is no *transition* (reward 0,
no flags, the action count stays 0). Without ``autoreset`` an ended world is simulated on but its
steps are no transitions either, so only its one episode is counted (catch evaluation).
Only the benchmark's deliberate batch-size-one loop (:mod:`physlearn.bench.sim` and the
batch-one half of :mod:`physlearn.bench.concurrent`) steps the simulator on its own.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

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
    return spaces.Box(
        np.broadcast_to(low, shape).astype(OBS_DTYPE), np.broadcast_to(high, shape).astype(OBS_DTYPE), dtype=OBS_DTYPE
    )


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
    if max_actions is not None and (
        isinstance(max_actions, bool) or not isinstance(max_actions, (int, np.integer)) or max_actions < 1
    ):
        raise InputError("max_actions", f"must be a positive integer or None, got {max_actions!r}")
    return max_actions


@dataclass(frozen=True)
class WorldChooser:
    """Picks each new episode's setup and start: fixed ones where given, else random from ``rng``."""

    setup: WorldSetup | None = None
    with_forces: bool = True

    def choose(
        self, rng: np.random.Generator, setup: WorldSetup | None = None, start: StartState | None = None
    ) -> tuple[WorldSetup, StartState]:
        chosen = setup or self.setup or random_setup(rng, self.with_forces)
        return chosen, start or sample_start(rng)

    def choose_many(self, rng: np.random.Generator, n: int) -> tuple[list[WorldSetup], list[StartState]]:
        """``n`` episodes' setups and starts: all setups first, then all starts, one after another.

        The order every caller shares (rollout workers' openings and restarts, catch evaluation's
        test worlds), so one seed gives the same worlds to each.
        """
        setups = [self.setup or random_setup(rng, self.with_forces) for _ in range(n)]
        return setups, [sample_start(rng) for _ in range(n)]


@dataclass(frozen=True)
class EpisodeEnd:
    """One finished episode: its world, how many actions it ran, and whether it ended with a catch."""

    world: int
    actions: int
    caught: bool


@dataclass
class StepResult:
    """One action in every world of an :class:`EpisodeBatch`; arrays over worlds.

    ``transition`` is false where the step was no action of an episode (a world's opening after
    an autoreset, or a world whose only episode has ended); there ``extrinsic`` is 0 and
    ``caught``, ``terminated`` and ``truncated`` are false.
    """

    obs: np.ndarray
    extrinsic: np.ndarray
    caught: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray
    transition: np.ndarray
    #: Episodes that ended with this step.
    ended: list[EpisodeEnd] = field(default_factory=list)


class EpisodeBatch:
    """Episodes in ``n_worlds`` worlds of one batched simulator; see the module doc.

    ``obs`` (M, 5, 22) float64 holds each world's latest 5 frames and ``n_actions`` (M,) each
    episode's actions so far. New episodes' setups and starts come from ``chooser`` and ``rng``.
    """

    def __init__(
        self,
        n_worlds: int,
        end_on_catch: bool = False,
        max_actions: int | None = DEFAULT_MAX_ACTIONS,
        *,
        autoreset: bool = False,
        chooser: WorldChooser | None = None,
        rng: np.random.Generator | None = None,
    ):
        self.n_worlds = n_worlds
        self.end_on_catch = bool(end_on_catch)
        self.max_actions = check_max_actions(max_actions)
        self.autoreset = autoreset
        self.chooser = chooser if chooser is not None else WorldChooser()
        self.rng = rng if rng is not None else np.random.default_rng()
        self.simulator = BatchedWorlds(n_worlds)
        self.obs = np.zeros((n_worlds, FRAMES_PER_ACTION, FRAME_SIZE))
        self.n_actions = np.zeros(n_worlds, dtype=np.int64)
        self.setups: list[WorldSetup | None] = [None] * n_worlds
        #: Each world's setup in list form, kept up to date on resets so steps need no Python loop.
        self.setup_lists = np.empty((n_worlds, len(PAIRS) + 1), dtype=object)
        #: Worlds whose episode ended on the last step: reset on the next (autoreset) or left ended.
        self._ended = np.zeros(n_worlds, dtype=bool)
        self._none = none_actions(n_worlds)
        self._no_flags = np.zeros(n_worlds, dtype=bool)

    def reset_worlds(
        self, indices: Sequence[int] | np.ndarray, setups: Sequence[WorldSetup], starts: Sequence[StartState]
    ) -> None:
        """New setups and starts for the worlds at ``indices``; their action counts restart at zero."""
        indices = np.asarray(indices, dtype=int)
        self.simulator.reset_worlds(indices, setups, starts)
        self.n_actions[indices] = 0
        self._ended[indices] = False
        for m, setup in zip(indices, setups):
            self.setups[m] = setup
            self.setup_lists[m] = setup.to_list()

    def begin(
        self, setups: Sequence[WorldSetup] | None = None, starts: Sequence[StartState] | None = None
    ) -> np.ndarray:
        """Start an episode in every world (given setups and starts, else drawn), run the opening; returns ``obs``."""
        if setups is None or starts is None:
            drawn_setups, drawn_starts = self.chooser.choose_many(self.rng, self.n_worlds)
            setups = drawn_setups if setups is None else setups
            starts = drawn_starts if starts is None else starts
        self.reset_worlds(np.arange(self.n_worlds), setups, starts)
        self.simulator.run_opening(self.obs)
        return self.obs

    def stagger(self, rng: np.random.Generator) -> None:
        """Cut each world's first episode short at a random point, so the worlds spread over a trial's phases."""
        if self.max_actions is not None:
            self.n_actions[:] = rng.integers(0, self.max_actions, self.n_worlds)

    def step(self, actions: np.ndarray) -> StepResult:
        """Run one action per world (openings where worlds restart): rewards, catches and episode ends."""
        if self.autoreset and self._ended.any():
            restarting = self._ended.copy()
            idx = np.flatnonzero(restarting)
            setups, starts = self.chooser.choose_many(self.rng, len(idx))
            self.reset_worlds(idx, setups, starts)
            actions = np.where(restarting, self._none, actions)
            transition = ~restarting
        else:
            transition = ~self._ended
        start_frame = self.obs[:, -1].copy()
        self.simulator.step_action(actions, self.obs)
        reward, caught = extrinsic_reward(start_frame, self.obs[:, -1])
        self.n_actions += transition
        caught &= transition
        terminated = caught if self.end_on_catch else self._no_flags.copy()
        if self.max_actions is None:
            truncated = self._no_flags.copy()
        else:
            truncated = transition & (self.n_actions >= self.max_actions) & ~terminated
        ended = terminated | truncated
        ends = [EpisodeEnd(int(m), int(self.n_actions[m]), bool(caught[m])) for m in np.flatnonzero(ended)]
        self._ended = ended if self.autoreset else self._ended | ended
        extrinsic = np.where(transition, reward, 0.0)
        return StepResult(self.obs, extrinsic, caught, terminated, truncated, transition, ends)

    @property
    def held(self) -> np.ndarray:
        """Each world's held puck index, or -1."""
        return self.simulator.held.copy()

    @property
    def live(self) -> np.ndarray:
        """Worlds whose episode has not ended (without autoreset: still in their one episode)."""
        return ~self._ended


def none_actions(n_worlds: int) -> np.ndarray:
    return np.full(n_worlds, int(Action.NONE), dtype=np.int64)


def record_frames(
    policy, setup: WorldSetup | list, start: StartState | dict | None, n_actions: int, epsilon: float, seed: int
) -> np.ndarray:
    """The frames (5 + 5 n_actions, 22) of ``policy`` playing ``n_actions`` actions in one world (a video's frames).

    ``policy.select_action(states (1, 5, 22) float32, epsilon)`` picks the actions; ``start``
    ``None`` draws the start state from ``seed``. The episode never ends (no catch end, no limit).
    """
    episode = EpisodeBatch(1, end_on_catch=False, max_actions=None)
    first = start if start is not None else sample_start(np.random.default_rng(seed))
    frames = [episode.begin([as_setup(setup, "setup")], [as_start(first, "start")])[0].copy()]
    for _ in range(n_actions):
        action = policy.select_action(episode.obs.astype(OBS_DTYPE), epsilon)
        frames.append(episode.step(np.asarray(action, dtype=np.int64)).obs[0].copy())
    return np.concatenate(frames)
