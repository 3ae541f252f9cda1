"""The oracle: our own simulator, with each trial's true setup, started from a window's last input frame.

It shows how far a predictor is from the physics. For each window the batched simulator is given
the trial's setup (pair strengths, heavy puck) and the last input frame's state: puck positions and
velocities, cursor, held puck. What a frame does not record is unknown to it too: the pucks' spin
(set to zero) and the contact history Box2D warm-starts from (none: it is cleared before every batch, so a window's
answer does not depend on the windows simulated before it in its slot, nor on the batch width). The
simulator applies the drag impulse of a held puck right after recording a frame, so it is applied
once before the first step. Each later frame's cursor and held puck are taken from the data, as the
models get them: the cursor is moved there (its velocity set so that one frame of NONE lands on it),
and a change of held puck is a CLICK.
"""

from __future__ import annotations

import numpy as np

from physlearn.data.shards import TrialSet
from physlearn.data.windows import INPUT_FRAMES
from physlearn.world.constants import CURSOR_DECAY, DT
from physlearn.world.cursor import Action
from physlearn.world.layout import CURSOR, POS, VEL, held_puck, puck_view
from physlearn.world.setups import WorldSetup
from physlearn.world.simulator import BatchedWorlds
from physlearn.world.start_states import sample_starts

#: Windows an oracle simulates side by side in one batched space: the batch width of both oracles, this module's
#: :func:`oracle_rollouts` and :class:`physlearn.training.world_measures.SimulatorOracle`. Building the space costs
#: CPU per world, which a one-step window repays only once, so width beyond 1024 is waste: 1024 measured 2 to 4 times
#: cheaper in CPU than 4096 on both oracles' one-step workloads (10,000 and 8,192 windows). It is only a speed
#: setting: each batch starts with the contact history cleared (:meth:`BatchedWorlds.forget_contacts`) and every
#: world is solved on its own, so the width does not move the answers.
ORACLE_WORLDS = 1024


def trial_setups(trials: TrialSet) -> list[WorldSetup] | None:
    """Every trial's setup from the set's manifest, or None where the manifest does not list them."""
    setups = trials.manifest.get("setups")
    if not isinstance(setups, list) or len(setups) != trials.n_trials:
        return None
    return [WorldSetup.parse(s, f"setups[{k}]") for k, s in enumerate(setups)]


def _simulate(worlds: BatchedWorlds, setups: list[WorldSetup], windows: np.ndarray, horizon: int) -> np.ndarray:
    """Pucks (M, horizon, 4, 4) of the frames after ``windows`` (M, 5 + horizon, 22), in ``worlds``' first M slots."""
    n = len(windows)
    slots = np.arange(n)
    worlds.reset_worlds(slots, setups, sample_starts(np.random.default_rng(0), 1) * n)
    last = windows[:, INPUT_FRAMES - 1].astype(np.float64)
    pucks = puck_view(last)
    worlds.pos[slots] = pucks[..., POS]
    worlds.vel[slots] = pucks[..., VEL]
    worlds.cursor_pos[slots] = last[:, CURSOR]
    worlds.held[slots] = held_puck(last)
    # The impulse the simulator gives the held puck right after recording a frame (module doc).
    worlds.drag_held_pucks()
    worlds.forget_contacts()  # the windows simulated before in these slots leave no contact history
    out = np.empty((n, horizon) + pucks.shape[1:])
    for h in range(horizon):
        following = windows[:, INPUT_FRAMES + h].astype(np.float64)
        worlds.cursor_vel[slots] = (following[:, CURSOR] - worlds.cursor_pos[slots]) / (DT * CURSOR_DECAY)
        actions = np.full(worlds.n_worlds, Action.NONE)
        actions[slots] = np.where(held_puck(following) != worlds.held[slots], Action.CLICK, Action.NONE)
        out[:, h] = puck_view(worlds.step_frame(actions, first_of_action=True)[:n])
    return out


def oracle_rollouts(
    trials: TrialSet, trial: np.ndarray, start: np.ndarray, horizon: int, setups: list[WorldSetup] | None = None
) -> np.ndarray:
    """The oracle's pucks (S, horizon, 4, 4) for the windows whose first input frame is ``start`` of ``trial``."""
    setups = setups if setups is not None else trial_setups(trials)
    if setups is None:
        raise ValueError(f"{trials.directory}: the manifest lists no per-trial setups, so there is no oracle")
    windows = trials.frames[trial[:, None], start[:, None] + np.arange(INPUT_FRAMES + horizon)]
    worlds = BatchedWorlds(min(ORACLE_WORLDS, max(1, len(trial))))
    out = np.empty((len(trial), horizon) + puck_view(windows[:1, 0]).shape[1:])
    for k in range(0, len(trial), worlds.n_worlds):
        part = slice(k, k + worlds.n_worlds)
        out[part] = _simulate(worlds, [setups[t] for t in trial[part]], windows[part], horizon)
    return out
