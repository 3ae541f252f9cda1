"""Stateless skills: the building blocks of experiments, each mapping a world's current frames to one action.

A skill names an intention (reach puck B, bring the held puck to C, throw it at D ..) and :func:`skill_actions`
turns it into the primitive action (docs/environment.md: NONE, +X, -X, +Y, -Y, CLICK) that serves it **now**, from
the frames alone. No state is kept between calls, so an agent may choose a skill every action (or every k actions)
and its replay and Q-learning stay as they are: the skill index is its action, the primitive action the world's.

Why a planner: the cursor is an inertial point (:mod:`physlearn.world.cursor`): a push adds 1 m/s a frame on one
axis for the action's 5 frames (5 m/s), an axis not pushed keeps 0.9 of its speed a frame. From rest one push
coasts 1 m; a push and the opposite push move it 0.42 m and stop it. So a skill that steers the cursor tries every
two-action sequence of the four pushes and NONE (25), coasts on, and keeps the first action of the cheapest:

* **intercept** (reach): the cost is how close the cursor comes to the target puck (its centre predicted straight
  on, folded at the walls) at the frames where a click would be read, the first frame of an action (a click acts
  after the cursor's first move of its action: :meth:`~physlearn.world.simulator.BatchedWorlds.step_frame`), sooner
  preferred. A click is sent as soon as it would land within reach of the target, moving or not, and the target is
  the nearest puck there (a click grabs the nearest within :data:`~physlearn.world.constants.GRAB_RADIUS`).
* **settle** (bring_to): the cost is the cursor's mean distance to a point over the coming actions, so it gets there
  and stays: a held puck is pulled towards the cursor (0.2 N s per metre each frame) and held pucks are damped
  hard, so the puck comes to rest where the cursor rests.

The cursor's velocity is not a frame column; given the last k >= 2 frames (an observation (n, 5, 22)) it is read
from the last two, given one frame it is taken as zero (the planner then re-plans each action from a guess).
A throw pushes the cursor along the line from the held puck to its target until the puck's own velocity is aimed at
the target and fast enough to reach it (a released puck keeps the held damping, docs/world.md, so it coasts only
about a tenth of its speed in metres), then clicks.
"""

from __future__ import annotations

import numpy as np

from physlearn.world.constants import (
    ARENA_HEIGHT,
    ARENA_WIDTH,
    CENTRE_X_MAX,
    CENTRE_X_MIN,
    CENTRE_Y_MAX,
    CENTRE_Y_MIN,
    CURSOR_ACCELERATION,
    CURSOR_DECAY,
    DRAG_IMPULSE_GAIN,
    DT,
    FRAMES_PER_ACTION,
    GRAB_RADIUS,
    HEAVY_MASS,
    HELD_DAMPING,
    LIGHT_MASS,
    N_PUCKS,
    PUCK_AREA,
    PUCK_NAMES,
    PUCK_RADIUS,
)
from physlearn.world.cursor import Action
from physlearn.world.layout import CURSOR, POS, VEL, held_puck, puck_view

TARGETED = ("reach", "bring_to", "throw_at")
#: The menu: wait, then reach / bring_to / throw_at each puck, then release.
SKILLS: tuple[str, ...] = (
    ("wait",) + tuple(f"{verb}_{name}" for verb in TARGETED for name in PUCK_NAMES[:N_PUCKS]) + ("release",)
)
N_SKILLS = len(SKILLS)
WAIT = SKILLS.index("wait")
RELEASE = SKILLS.index("release")


def skill_index(name: str) -> int:
    """The index of skill ``name`` (``reach_B`` ..) in :data:`SKILLS`."""
    return SKILLS.index(name)


#: Per skill: its verb's index in ("wait",) + TARGETED + ("release",) and its target puck (-1: none).
_VERBS = ("wait",) + TARGETED + ("release",)
_VERB_OF = np.array([_VERBS.index(s.rsplit("_", 1)[0] if s.count("_") else s) for s in SKILLS])
_TARGET_OF = np.array([PUCK_NAMES.index(s.rsplit("_", 1)[1]) if s.count("_") else -1 for s in SKILLS])
_REACH, _BRING, _THROW = (_VERBS.index(v) for v in TARGETED)
_RELEASE_VERB = _VERBS.index("release")


def retargeted(order) -> np.ndarray:
    """Per skill (N_SKILLS,) the skill that aims at puck ``order[k]`` where it aimed at puck k (wait and release
    stay): how a skill chosen among relabelled pucks acts on the pucks they stand for
    (:mod:`physlearn.experimenter.frame`)."""
    return np.array(
        [
            skill if target < 0 else skill_index(f"{_VERBS[verb]}_{PUCK_NAMES[order[target]]}")
            for skill, (verb, target) in enumerate(zip(_VERB_OF, _TARGET_OF))
        ],
        dtype=np.int64,
    )


#: The planner's moves and its lookahead: two chosen actions, then coasting; costs read at each action's start.
MOVES = np.array([Action.NONE, Action.PLUS_X, Action.MINUS_X, Action.PLUS_Y, Action.MINUS_Y])
_PUSH = np.array([[0.0, 0.0], [1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]]) * CURSOR_ACCELERATION
PLAN_DEPTH = 2
COAST_ACTIONS = 6
_SEQUENCES = np.stack(np.meshgrid(*[np.arange(len(MOVES))] * PLAN_DEPTH, indexing="ij"), -1).reshape(-1, PLAN_DEPTH)
#: A click is sent when the cursor's next position is this close to the target's centre (a margin under reach).
CLICK_DISTANCE = 0.8 * GRAB_RADIUS
#: Intercept: each action of delay costs as much as this many metres of miss.
DELAY_COST = 0.05
#: bring_to: the held puck is brought to rest this far (m, rim to rim) from its target: near, not touching.
BRING_GAP = 0.1
#: ...and a path on which it touches the target costs as much as this many metres of miss.
KNOCK_COST = 1.0
#: ...and each m/s of the held puck's speed over CARRY_SPEED (m/s) as much as SPEED_COST metres.
CARRY_SPEED = 3.0
SPEED_COST = 0.2
TOUCH_DISTANCE = 2 * PUCK_RADIUS + 0.02
#: throw_at: the cursor is driven at this speed (m/s) along the line to the target...
THROW_SPEED = 10.0
#: ...and the puck is let go when its velocity's line passes the target's centre within this (m) and it is fast
#: enough to coast to it with a margin (a released puck keeps the held damping: it coasts speed * COAST_PER_SPEED m).
THROW_AIM = 1.2 * PUCK_RADIUS
COAST_PER_SPEED = DT / (1.0 - 1.0 / (1.0 + DT * HELD_DAMPING)) / (1.0 + DT * HELD_DAMPING)
THROW_MARGIN = 1.3
#: The slowest release that counts as a throw (the strategy coder's FAST_RELEASE is 1.5 m/s).
THROW_MIN_SPEED = 2.5
#: A held puck closer than this (m, rim to rim) and slower than RUN_UP_SPEED first backs off for a run-up.
RUN_UP_GAP = 0.5
RUN_UP_SPEED = 1.0
RUN_UP_DISTANCE = 1.5

_ARENA = np.array([ARENA_WIDTH, ARENA_HEIGHT])
_LOW = np.array([CENTRE_X_MIN, CENTRE_Y_MIN])
_HIGH = np.array([CENTRE_X_MAX, CENTRE_Y_MAX])


def _fold(pos: np.ndarray) -> np.ndarray:
    """Positions folded back into the free interior, as a puck bouncing off the walls would be."""
    span = _HIGH - _LOW
    offset = np.mod(pos - _LOW, 2 * span)
    return _LOW + np.where(offset > span, 2 * span - offset, offset)


def _cursor_state(frames: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(last frame (n, 22), cursor position (n, 2), cursor velocity (n, 2)) from (n, 22) or (n, k, 22) frames."""
    frames = np.asarray(frames, dtype=np.float64)
    if frames.ndim == 2:
        return frames, frames[:, CURSOR], np.zeros((len(frames), 2))
    last = frames[:, -1]
    if frames.shape[1] < 2:
        return last, last[:, CURSOR], np.zeros((len(frames), 2))
    return last, last[:, CURSOR], (last[:, CURSOR] - frames[:, -2, CURSOR]) / DT


def _rollout(pos: np.ndarray, vel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each sequence S of moves followed by coasting, from cursors at ``pos``, ``vel`` (n, 2): the cursor's
    positions (n, S, J, 2) at each click opportunity j (the first frame of the action after j+1 actions: one
    coasting move on) and at every frame (n, S, F, 2)."""
    n, s = len(pos), len(_SEQUENCES)
    p = np.broadcast_to(pos[:, None], (n, s, 2)).copy()
    v = np.broadcast_to(vel[:, None], (n, s, 2)).copy()
    clicks = np.empty((n, s, PLAN_DEPTH + COAST_ACTIONS, 2))
    every = np.empty((n, s, (PLAN_DEPTH + COAST_ACTIONS) * FRAMES_PER_ACTION, 2))
    for j in range(PLAN_DEPTH + COAST_ACTIONS):
        push = _PUSH[_SEQUENCES[:, j]] if j < PLAN_DEPTH else np.zeros((s, 2))
        decay = np.where(push != 0.0, 1.0, CURSOR_DECAY)
        for f in range(FRAMES_PER_ACTION):
            v = v * decay + push
            p = np.clip(p + v * DT, 0.0, _ARENA)
            every[:, :, j * FRAMES_PER_ACTION + f] = p
        clicks[:, :, j] = p + v * CURSOR_DECAY * DT
    return clicks, every


def _held_rollout(cursor_frames: np.ndarray, pos: np.ndarray, vel: np.ndarray) -> np.ndarray:
    """The held puck's centre (n, S, F, 2) at every frame of :func:`_rollout`'s cursor paths (n, S, F, 2), from
    ``pos``, ``vel`` (n, 2): the drag impulse and the held damping of the simulator, for a puck of middling mass
    (the mass is what an experiment is to find out), no contacts, no forces."""
    mass = 0.5 * (LIGHT_MASS + HEAVY_MASS) * PUCK_AREA
    keep = 1.0 / (1.0 + DT * HELD_DAMPING)
    p = np.broadcast_to(pos[:, None], cursor_frames.shape[:2] + (2,)).copy()
    v = np.broadcast_to(vel[:, None], p.shape).copy()
    out = np.empty_like(cursor_frames)
    for f in range(cursor_frames.shape[2]):
        v = v * keep
        p = np.clip(p + v * DT, _LOW, _HIGH)
        out[:, :, f] = p
        v = v + DRAG_IMPULSE_GAIN * (cursor_frames[:, :, f] - p) / mass
    return out


def _opportunity_frames() -> np.ndarray:
    """Frames from now to each click opportunity of :func:`_rollout` (J,)."""
    return FRAMES_PER_ACTION * np.arange(1, PLAN_DEPTH + COAST_ACTIONS + 1) + 1


def _predicted(pos: np.ndarray, vel: np.ndarray, frames: np.ndarray) -> np.ndarray:
    """A free puck's centre (n, len(frames), 2) ``frames`` from now: straight on, folded at the walls."""
    return _fold(pos[:, None, :] + vel[:, None, :] * (frames[None, :, None] * DT))


def plan_intercept(pos, vel, target_pos, target_vel) -> np.ndarray:
    """The move (n,) that brings each cursor soonest within click reach of its target puck (module doc)."""
    target = _predicted(target_pos, target_vel, _opportunity_frames())  # (n, J, 2)
    miss = np.linalg.norm(_rollout(pos, vel)[0] - target[:, None], axis=-1)  # (n, S, J)
    cost = (np.maximum(miss - CLICK_DISTANCE, 0.0) + DELAY_COST * np.arange(miss.shape[-1])).min(axis=-1)
    return MOVES[_SEQUENCES[cost.argmin(axis=1), 0]]


def plan_settle(pos, vel, point) -> np.ndarray:
    """The move (n,) that brings each cursor to rest at ``point`` (n, 2) (module doc)."""
    miss = np.linalg.norm(_rollout(pos, vel)[0] - point[:, None, None, :], axis=-1)
    return MOVES[_SEQUENCES[miss.mean(axis=-1).argmin(axis=1), 0]]


def plan_bring(pos, vel, pucks_pos, pucks_vel, held, target) -> np.ndarray:
    """The move (n,) that brings each held puck to rest BRING_GAP from its target without hitting anything: the
    mean distance of the held puck's predicted centre to the resting point, plus KNOCK_COST for a path on which it
    comes within touching of another puck (a hit while held, knocking, is another experiment), plus SPEED_COST a
    m/s of carrying speed over CARRY_SPEED (a fast puck overshoots: its lag on the cursor depends on its mass)."""
    rows = np.arange(len(pos))
    held_pos, target_pos = pucks_pos[rows, held], pucks_pos[rows, target]
    _, every = _rollout(pos, vel)
    puck = _held_rollout(every, held_pos, pucks_vel[rows, held])  # (n, S, F, 2)
    frames = np.arange(1, every.shape[2] + 1)
    others = np.stack([_predicted(pucks_pos[:, k], pucks_vel[:, k], frames) for k in range(N_PUCKS)], 1)
    gaps = np.linalg.norm(puck[:, :, None] - others[:, None], axis=-1)  # (n, S, 4, F)
    gaps[rows, :, held] = np.inf
    offset = held_pos - target_pos
    away = offset / np.maximum(np.linalg.norm(offset, axis=-1), 1e-9)[:, None]
    point = np.clip(target_pos + away * (2 * PUCK_RADIUS + BRING_GAP), _LOW, _HIGH)
    miss = np.linalg.norm(puck - point[:, None, None, :], axis=-1).mean(axis=-1)
    hits = (gaps < TOUCH_DISTANCE).any(axis=(-1, -2))
    speed = np.linalg.norm(np.diff(puck, axis=2), axis=-1) / DT
    fast = np.maximum(speed - CARRY_SPEED, 0.0).mean(axis=-1)
    return MOVES[_SEQUENCES[(miss + KNOCK_COST * hits + SPEED_COST * fast).argmin(axis=1), 0]]


def _axis_push(error: np.ndarray) -> np.ndarray:
    """The push (n,) along the axis with the larger velocity error (n, 2), in its direction."""
    axis = np.abs(error).argmax(axis=-1)
    sign = np.take_along_axis(error, axis[:, None], axis=-1)[:, 0] > 0
    return np.where(
        axis == 0, np.where(sign, Action.PLUS_X, Action.MINUS_X), np.where(sign, Action.PLUS_Y, Action.MINUS_Y)
    )


def _click_lands(cursor, cvel, pucks_pos, pucks_vel, target) -> np.ndarray:
    """Whether a click now would grab ``target`` (n,): the cursor after one coasting frame within CLICK_DISTANCE of
    the target's next centre, and no other puck nearer."""
    cursor_next = cursor + cvel * CURSOR_DECAY * DT
    dist = np.linalg.norm(pucks_pos + pucks_vel * DT - cursor_next[:, None], axis=-1)  # (n, 4)
    rows = np.arange(len(cursor))
    return (dist[rows, target] <= CLICK_DISTANCE) & (dist.argmin(axis=-1) == target)


def skill_actions(skills: np.ndarray, frames: np.ndarray) -> np.ndarray:
    """skills (n,) int indices into SKILLS, frames (n, 22) each world's current (last) frame, or (n, k, 22) its last
    k frames (then the cursor's velocity is read from the last two) -> (n,) int64 primitive actions."""
    skills = np.asarray(skills, dtype=np.int64)
    last, cursor, cvel = _cursor_state(frames)
    if skills.shape != (len(last),) or skills.min(initial=0) < 0 or skills.max(initial=0) >= N_SKILLS:
        raise ValueError(f"skills must be ({len(last)},) indices 0..{N_SKILLS - 1}, got {skills!r}")
    verb, target = _VERB_OF[skills], _TARGET_OF[skills]
    rows = np.arange(len(last))
    held = held_puck(last)
    holding = held >= 0
    pucks = puck_view(last)
    pos, vel = pucks[..., POS], pucks[..., VEL]
    safe_target = np.maximum(target, 0)
    safe_held = np.maximum(held, 0)
    target_pos, target_vel = pos[rows, safe_target], vel[rows, safe_target]
    held_pos, held_vel = pos[rows, safe_held], vel[rows, safe_held]
    actions = np.full(len(last), int(Action.NONE), dtype=np.int64)

    # reach: let go of another puck, click when it would land, else intercept.
    reach = verb == _REACH
    actions[reach & holding & (held != target)] = Action.CLICK
    chase = reach & ~holding
    if chase.any():
        idx = np.flatnonzero(chase)
        lands = _click_lands(cursor[idx], cvel[idx], pos[idx], vel[idx], target[idx])
        moves = plan_intercept(cursor[idx], cvel[idx], target_pos[idx], target_vel[idx])
        actions[idx] = np.where(lands, int(Action.CLICK), moves)

    # bring_to and throw_at act only while holding another puck than the target.
    carrying = holding & (held != target)
    bring = (verb == _BRING) & carrying
    if bring.any():
        idx = np.flatnonzero(bring)
        actions[idx] = plan_bring(cursor[idx], cvel[idx], pos[idx], vel[idx], held[idx], target[idx])

    throw = (verb == _THROW) & carrying
    if throw.any():
        idx = np.flatnonzero(throw)
        actions[idx] = _throw_actions(cursor[idx], cvel[idx], held_pos[idx], held_vel[idx], target_pos[idx])

    actions[(verb == _RELEASE_VERB) & holding] = Action.CLICK
    return actions


def _throw_actions(cursor, cvel, held_pos, held_vel, target_pos) -> np.ndarray:
    """throw_at's action (n,) for worlds holding a puck at ``held_pos`` moving ``held_vel`` (module doc)."""
    to_target = target_pos - held_pos
    distance = np.maximum(np.linalg.norm(to_target, axis=-1), 1e-9)
    toward = to_target / distance[:, None]
    speed = np.linalg.norm(held_vel, axis=-1)
    heading = held_vel / np.maximum(speed, 1e-9)[:, None]
    along = (to_target * heading).sum(axis=-1)
    miss = np.abs(to_target[:, 0] * heading[:, 1] - to_target[:, 1] * heading[:, 0])
    gap = distance - 2 * PUCK_RADIUS
    aimed = (along > 0) & (miss <= THROW_AIM)
    fast = speed >= np.maximum(THROW_MIN_SPEED, THROW_MARGIN * gap / COAST_PER_SPEED)
    release = aimed & fast
    closing = (held_vel * toward).sum(axis=-1)
    run_up = (gap < RUN_UP_GAP) & (closing < RUN_UP_SPEED)
    back_point = np.clip(target_pos - toward * RUN_UP_DISTANCE, _LOW, _HIGH)
    actions = _axis_push(toward * THROW_SPEED - cvel)
    if run_up.any():
        actions[run_up] = plan_settle(cursor[run_up], cvel[run_up], back_point[run_up])
    return np.where(release, int(Action.CLICK), actions).astype(np.int64)
