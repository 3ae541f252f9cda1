"""Coding play into Bramley et al.'s (2018) strategies, from the frames alone.

A **control period** runs from the frame a puck becomes held to the frame it is let go. People's periods
were coded by hand from videos into nine categories (``physlearn/reference/bramley_strategies.json``); here
each period is coded by kinematic rules over its frames and a follow-through window after the release.

**Target pucks.** A person was answering a question about two pucks (the asked pair, or the two pucks
compared). An agent has no question, so the targets are read from what the period does: the held puck and
its *partner*, the other puck that comes closest to it during the hold and the follow-through (the pair
whose interaction the period puts on show). The one exception is a period that carries the held puck away
from every other puck (see deconfounding): that puck is then not a target, and the targets are the two
other pucks closest to each other at the release.

**Rules** (thresholds below; speeds are the held puck's, from the frames' velocity columns):

* *throwing*: released at >= ``FAST_RELEASE`` and touches no other puck within the follow-through.
* *launching*: released at >= ``FAST_RELEASE`` and then touches another puck within the follow-through.
* *knocking*: while held, the puck hits another puck, approaching it at >= ``KNOCK_SPEED``.
* *shaking*: while held, the puck's direction of motion reverses (turns by more than 90 degrees between
  moving stretches) at least ``SHAKE_REVERSALS`` times within ``SHAKE_WINDOW`` frames, at >= ``SHAKE_SPEED``.
* *encroaching*: while held, the puck is brought towards its partner: their gap shrinks by at least
  ``ENCROACH_APPROACH`` and to at most half of what it was, or they stay within ``STICK_GAP`` of touching for
  ``STICK_FRAMES`` frames.
* *deconfounding*: the held puck's distance to its nearest other puck grows by at least ``DECONFOUND_GAIN``
  over the hold and ends at least ``DECONFOUND_CLEAR`` from every other puck.
* Knocking and launching subsume encroaching (a hit ends an approach). One flag left: that code; several:
  *multiple*; none: *controlling* if the puck was grabbed moving (>= ``CONTROL_SPEED``) or the hold stopped
  another puck by touching it, and it was let go slower than ``FAST_RELEASE``; otherwise *unclear*.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from physlearn.paths import BRAMLEY_STRATEGIES
from physlearn.userfiles import read_json
from physlearn.world.constants import N_PUCKS, PUCK_RADIUS
from physlearn.world.layout import POS, VEL, held_puck, puck_view

CODES = (
    "encroaching",
    "knocking",
    "launching",
    "throwing",
    "shaking",
    "deconfounding",
    "controlling",
    "multiple",
    "unclear",
)

#: A release at least this fast (m/s) is a throw or a launch. The random interactor drops below 1 m/s and
#: throws at 2-6 m/s; a puck dragged at walking pace moves about 1 m/s.
FAST_RELEASE = 1.5
#: Frames after a release (1 s, or until the next grab) in which a launched puck may hit another.
FOLLOW_THROUGH = 60
#: Centres closer than this touch (a little slack over 2 radii: frames are 1/60 s apart).
TOUCH_DISTANCE = 2 * PUCK_RADIUS + 0.02
#: A touch while held is a knock when the pucks approach at least this fast (m/s): Box2D's restitution
#: threshold, below which a contact does not bounce.
KNOCK_SPEED = 1.0
#: Shaking: this many reversals of direction within SHAKE_WINDOW frames (2 s), moving at least SHAKE_SPEED (m/s).
SHAKE_REVERSALS = 3
SHAKE_WINDOW = 120
SHAKE_SPEED = 0.5
#: Frames over which the direction of motion is compared when looking for reversals (1/6 s).
SHAKE_LAG = 10
#: Encroaching: the gap to the partner shrinks by at least this much (m) and to at most half...
ENCROACH_APPROACH = 0.5
#: ...or the two stay within this gap (m, between rims) for STICK_FRAMES frames.
STICK_GAP = 0.1
STICK_FRAMES = 30
#: Deconfounding: the nearest other puck ends at least DECONFOUND_GAIN (m) further away than at the grab,
#: and at least DECONFOUND_CLEAR (m, between centres) from the held puck.
DECONFOUND_GAIN = 1.0
DECONFOUND_CLEAR = 1.5
#: Controlling: the puck was grabbed moving at least this fast (m/s).
CONTROL_SPEED = 1.0


@dataclass(frozen=True)
class ControlPeriod:
    """One grab-to-release period: frames ``start`` (first held) to ``end`` (first not held, or T)."""

    start: int
    end: int
    puck: int
    targets: tuple[int, int]
    code: str
    flags: tuple[str, ...]


def control_periods(frames: np.ndarray) -> list[tuple[int, int, int]]:
    """(start, end, puck) of every hold in frames (T, 22): start is the first held frame, end the first after."""
    which = held_puck(frames)
    periods = []
    t, n = 0, len(frames)
    while t < n:
        if which[t] < 0:
            t += 1
            continue
        start, puck = t, int(which[t])
        while t < n and which[t] == puck:
            t += 1
        periods.append((start, t, puck))
    return periods


def _distances(pos: np.ndarray) -> np.ndarray:
    """Centre distances (T, 4, 4) between pucks."""
    return np.linalg.norm(pos[:, :, None, :] - pos[:, None, :, :], axis=-1)


def _approach_speeds(pos: np.ndarray, vel: np.ndarray, puck: int) -> np.ndarray:
    """How fast (T, 4) each puck and ``puck`` close on each other (positive: approaching)."""
    offset = pos - pos[:, puck : puck + 1]
    rel = vel - vel[:, puck : puck + 1]
    dist = np.maximum(np.linalg.norm(offset, axis=-1), 1e-9)
    dist[:, puck] = np.inf
    return -(offset * rel).sum(axis=-1) / dist


def _reversals(vel: np.ndarray) -> np.ndarray:
    """Frames at which the direction of motion has turned by more than 90 degrees since SHAKE_LAG / 2 frames
    or more before (only frames moving at SHAKE_SPEED or faster count)."""
    speed = np.linalg.norm(vel, axis=-1)
    step = max(1, SHAKE_LAG // 2)
    times, last = [], None
    for t in np.nonzero(speed >= SHAKE_SPEED)[0][::step]:
        direction = vel[t] / speed[t]
        if last is not None and t - last[0] >= step:
            if direction @ last[1] < 0.0:
                times.append(t)
            last = (t, direction)
        elif last is None:
            last = (t, direction)
    return np.array(times, dtype=int)


def _shaking(vel: np.ndarray) -> bool:
    """SHAKE_REVERSALS reversals within SHAKE_WINDOW frames: moved rapidly back and forth."""
    times = _reversals(vel)
    if len(times) < SHAKE_REVERSALS:
        return False
    spans = times[SHAKE_REVERSALS - 1 :] - times[: len(times) - SHAKE_REVERSALS + 1]
    return bool((spans <= SHAKE_WINDOW).any())


class _TrialKinematics:
    """One trial's positions, velocities and centre distances (float64), and each held puck's approach speeds:
    what every control period of the trial reads, computed once for all of them (a catch agent's trial has
    about 200 periods, and each read the whole trial's distances again)."""

    def __init__(self, frames: np.ndarray):
        pucks = puck_view(np.asarray(frames, dtype=np.float64))
        self.pos, self.vel = pucks[..., POS], pucks[..., VEL]
        self.dist = _distances(self.pos)
        self._approach: dict[int, np.ndarray] = {}

    def approach(self, puck: int) -> np.ndarray:
        """:func:`_approach_speeds` of ``puck``, computed once."""
        if puck not in self._approach:
            self._approach[puck] = _approach_speeds(self.pos, self.vel, puck)
        return self._approach[puck]


def code_period(
    frames: np.ndarray,
    start: int,
    end: int,
    puck: int,
    next_grab: int | None = None,
    kinematics: _TrialKinematics | None = None,
) -> ControlPeriod:
    """Code one control period of ``frames`` (T, 22); ``next_grab`` bounds its follow-through window;
    ``kinematics``: the trial's, where :func:`code_trial` shares them between its periods."""
    kinematics = kinematics or _TrialKinematics(frames)
    vel, dist = kinematics.vel, kinematics.dist
    stop = min(len(frames), end + FOLLOW_THROUGH, next_grab if next_grab is not None else len(frames))
    others = [j for j in range(N_PUCKS) if j != puck]
    hold = slice(start, end)

    near_at_grab = dist[start, puck, others].min()
    near_at_release = dist[end - 1, puck, others].min()
    deconfounding = near_at_release - near_at_grab >= DECONFOUND_GAIN and near_at_release >= DECONFOUND_CLEAR
    partner = others[int(dist[start:stop, puck, others].min(axis=0).argmin())]
    if deconfounding:
        rest = [(i, j) for i in others for j in others if i < j]
        targets = min(rest, key=lambda p: dist[end - 1, p[0], p[1]])
    else:
        targets = tuple(sorted((puck, partner)))

    gap = dist[hold, puck, partner]
    encroaching = (gap[0] - gap.min() >= ENCROACH_APPROACH and gap.min() <= gap[0] / 2) or int(
        (gap <= TOUCH_DISTANCE + STICK_GAP).sum()
    ) >= STICK_FRAMES
    touching = dist[:, puck] <= TOUCH_DISTANCE
    touching[:, puck] = False
    approach = kinematics.approach(puck)
    knocking = bool((touching[hold] & (approach[hold] >= KNOCK_SPEED)).any())
    release_speed = float(np.linalg.norm(vel[end - 1, puck])) if end < len(frames) else 0.0
    fast = release_speed >= FAST_RELEASE
    hits_after = bool(touching[end:stop].any())
    launching = fast and hits_after
    throwing = fast and not hits_after
    shaking = _shaking(vel[hold, puck])

    flags = {
        "encroaching": encroaching,
        "knocking": knocking,
        "launching": launching,
        "throwing": throwing,
        "shaking": shaking,
        "deconfounding": deconfounding,
    }
    if knocking or launching:
        flags["encroaching"] = False
    found = tuple(name for name in CODES if flags.get(name))
    if len(found) == 1:
        code = found[0]
    elif found:
        code = "multiple"
    else:
        grabbed_moving = float(np.linalg.norm(vel[start, puck])) >= CONTROL_SPEED
        stopped_another = bool(touching[hold].any())
        code = "controlling" if (grabbed_moving or stopped_another) and not fast else "unclear"
    return ControlPeriod(start, end, puck, targets, code, found)


def code_trial(frames: np.ndarray) -> list[ControlPeriod]:
    """Every control period of one trial (T, 22), coded."""
    periods = control_periods(np.asarray(frames))
    starts = [p[0] for p in periods[1:]] + [None]
    kinematics = _TrialKinematics(frames) if periods else None
    return [code_period(frames, s, e, k, nxt, kinematics) for (s, e, k), nxt in zip(periods, starts)]


def tally(trials) -> dict:
    """Shares of each code over all control periods of ``trials`` (each (T, 22)), and periods per trial."""
    counts = dict.fromkeys(CODES, 0)
    n_trials = 0
    for frames in trials:
        n_trials += 1
        for period in code_trial(frames):
            counts[period.code] += 1
    total = sum(counts.values())
    return {
        "trials": n_trials,
        "control_periods": total,
        "per_trial": total / n_trials if n_trials else 0.0,
        "share": {code: (counts[code] / total if total else 0.0) for code in CODES},
    }


def people() -> dict:
    """Bramley et al.'s tallies (force and mass questions) and definitions, as shipped with the package."""
    return read_json(BRAMLEY_STRATEGIES)
