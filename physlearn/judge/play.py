"""One judged trial: a :class:`~physlearn.judge.policies.TrialPolicy` plays n worlds side by side, every frame kept.

Through :class:`~physlearn.envs.episodes.EpisodeBatch` like every loop that steps an agent (its opening: 5 frames
with the cursor resting; then one action of 5 frames at a time). The episode never ends on a catch and has no
action limit: the trial is ``trial_frames`` frames long, the opening's included, as a trial of the data sets.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from physlearn.envs.episodes import OBS_DTYPE, EpisodeBatch
from physlearn.errors import InputError
from physlearn.judge.judging import question_name
from physlearn.judge.policies import TrialPolicy
from physlearn.world.constants import FRAMES_PER_ACTION, OPENING_FRAMES
from physlearn.world.cursor import N_ACTIONS
from physlearn.world.setups import WorldSetup
from physlearn.world.start_states import StartState


def checked_actions(actions: np.ndarray, n_worlds: int, name: str) -> np.ndarray:
    """A policy's actions as (n,) int64 in range; anything else is an :class:`InputError` naming the agent."""
    actions = np.asarray(actions)
    if actions.shape != (n_worlds,) or not np.issubdtype(actions.dtype, np.integer):
        raise InputError(
            f"agent {name}", f"act() must give {n_worlds} integer actions, gave {actions.dtype} {actions.shape}"
        )
    if actions.min() < 0 or actions.max() >= N_ACTIONS:
        raise InputError(f"agent {name}", f"act() gave an action outside 0..{N_ACTIONS - 1}")
    return actions.astype(np.int64)


def play_trial(
    policy: TrialPolicy,
    setups: Sequence[WorldSetup],
    starts: Sequence[StartState],
    questions: list | None,
    trial_frames: int,
) -> np.ndarray:
    """The frames (n, trial_frames, 22) float32 of ``policy`` playing one trial in each world."""
    n = len(setups)
    episode = EpisodeBatch(n, end_on_catch=False, max_actions=None)
    frames = [episode.begin(list(setups), list(starts)).astype(OBS_DTYPE)]
    policy.reset(n, None if questions is None else [question_name(q) for q in questions])
    for _ in range(math.ceil(max(0, trial_frames - OPENING_FRAMES) / FRAMES_PER_ACTION)):
        actions = checked_actions(policy.act(episode.obs.astype(OBS_DTYPE)), n, policy.name)
        frames.append(episode.step(actions).obs.astype(OBS_DTYPE))
    return np.concatenate(frames, axis=1)[:, :trial_frames]
