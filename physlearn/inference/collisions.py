"""Collisions between two pucks, and what one says about their masses through perceptual noise.

Both learners read collisions (the evidence for masses: a puck that feels no force never shows its mass in free
motion). :func:`collision_steps` finds the clean ones in exact frames; the noise-free learner weighs their exact
velocity changes (:mod:`physlearn.experimenter.collisions`), the perceiving learner
(:class:`~physlearn.inference.segments.SegmentObserver`) sees positions only, through noise, and reads each
collision as :class:`PerceivedCollisions` does.

**The momentum balance through noise.** For a collision of pucks i and j, each puck's velocity before and after is
the slope of a least-squares line through its seen positions over up to ``n`` free frames on each side (frames
where it touches nothing and is not held; the frames while the two touch are skipped). A line through frames with
offsets ``c_s`` from their mean has slope ``sum_s w_s x_s`` with ``w_s = c_s / (dt sum c^2)``, so with seen
positions ``x_s + sigma eps_s`` the measured velocity change of puck p is ``D_p + sigma eta_p`` with
``eta_p ~ N(0, s_p^2)`` per coordinate, ``s_p^2 = sum w^2`` over both lines: the velocity noise that sigma implies.

The contact impulse is equal and opposite, ``M_i D_i = -M_j D_j``. Write it through the relative velocity change
``g = D_i - D_j``, whatever the masses: ``D_i = W_j g``, ``D_j = -W_i g`` with normalised masses
``W_i = M_i / (M_i + M_j)``, ``W_j = 1 - W_i`` (an elastic bounce's ``g`` is set by the approach, not the masses).
The impulse is unknown, so the balance is scored at the ``g`` that fits the two measurements best (the profile
likelihood over ``g``), which leaves

    log p(seen | masses) = -|W_i D_i + W_j D_j|^2 / (2 sigma^2 V) + const,   V = W_i^2 s_i^2 + W_j^2 s_j^2:

the momentum balance's misfit over its own variance. Only the ratio ``M_i / M_j`` enters, so it is scale-free in
the masses' common factor. Integrating over a flat prior on ``g`` instead adds ``-log V``, an Occam term that the
frames do not move: it favoured equal masses in every collision and, when one puck's line is much noisier than the
other's, that puck light, so at people's noise passive play grew surer of a wrong heavy puck (measured: the true
heavy puck's log score at 45 s, 40 worlds, sigma 0.8 m, -1.71 with it, below the uniform prior's -1.61, and -1.42
without). With the measured changes split into the exact frames' part and the noise's (``D = D0 + sigma eta``),
``|W_i D_i + W_j D_j|^2 = a + 2 sigma b + sigma^2 c`` with sigma-free ``a``, ``b``, ``c`` per setup:
:class:`CollisionEvidence` keeps their sums over collisions (divided by ``V``), so any sigma is scored from one
pass, as the segments' evidence is.

**Damping.** A puck once held keeps the held damping after it is let go (10 per second: its speed falls by a sixth
every frame), so a straight line through its seen positions measures a velocity well below the one it hit with,
and the balance names the wrong heavy puck with certainty (measured: a puck pushed into another one with four
actions, read at 0.02 m of noise, gave the light one). So the lines are drawn in damped time: with ``f_s`` the
damping factor of the step into frame ``s`` (each puck's own, :func:`collision_steps`'s ``damped``), a free puck
moves ``x_{e+n} = x_e + dt v_e tau_n``, ``tau_n = sum_{m<=n} prod_{l<=m} f_{e+l}`` after frame ``e``, and the slope
in ``tau`` is its velocity at the line's end nearest the collision (:func:`_damped_time`). A line keeps only the
frames over which the damping leaves half that speed (``LINE_SPEED_KEPT``): a damped puck all but stops within a
dozen frames, and from then on it moves by the pair forces, which a line neglects, so a longer line would read a
biased velocity as a precise one. A once-held puck's velocity is seen over about 4 frames, so through noise a
collision of it says little (as a person sees little of a puck that stops at once). Each velocity is then
carried by the damping to the collision's step, the one whose contact solve gave the impulse, so both pucks'
changes are the impulse's alone. A free puck's damping (0.05 per second) changes a line's velocity by about 2%.

It neglects the pair forces over the lines' frames, and detecting a collision (that two pucks touched and
bounced) reads the exact frames, as the segments' starts do: only the velocities are perceived. The noise on the
lines' frames is drawn per frame, apart from the segments' own draws.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from physlearn.models.relational import FREE_DAMPING_FACTOR, HELD_DAMPING_FACTOR
from physlearn.world.constants import (
    CENTRE_X_MAX,
    CENTRE_X_MIN,
    CENTRE_Y_MAX,
    CENTRE_Y_MIN,
    DT,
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
#: The fewest frames a line on either side of a perceived collision needs (two give a slope but no fit).
MIN_LINE_FRAMES = 3
#: A line keeps only the frames over which its puck keeps this share of its speed at the collision's side (module
#: doc): beyond them a damped puck's motion is the pair forces', which the line neglects.
LINE_SPEED_KEPT = 0.5

_PAIR_I, _PAIR_J = np.triu_indices(N_PUCKS, k=1)


def _gaps(pos: np.ndarray) -> np.ndarray:
    """(T, 4, 4) distances between the puck centres ``pos`` (T, 4, 2); infinite on the diagonal."""
    gaps = np.linalg.norm(pos[:, :, None] - pos[:, None], axis=-1)
    gaps[:, np.arange(N_PUCKS), np.arange(N_PUCKS)] = np.inf
    return gaps


def _near_wall(pos: np.ndarray) -> np.ndarray:
    """(...) bool: the centres ``pos`` (..., 2) within WALL_CLEARANCE of a wall's free range."""
    return (
        (pos[..., 0] < CENTRE_X_MIN + WALL_CLEARANCE)
        | (pos[..., 0] > CENTRE_X_MAX - WALL_CLEARANCE)
        | (pos[..., 1] < CENTRE_Y_MIN + WALL_CLEARANCE)
        | (pos[..., 1] > CENTRE_Y_MAX - WALL_CLEARANCE)
    )


def damping_factors(damped: np.ndarray) -> np.ndarray:
    """Each puck's velocity factor over each step (the damping alone), for ``damped`` as :func:`collision_steps`
    takes it: the held damping's where true, the free one's elsewhere."""
    return np.where(damped, HELD_DAMPING_FACTOR, FREE_DAMPING_FACTOR)


def collision_steps(frames: np.ndarray, damped: np.ndarray) -> list[tuple[int, int, int, np.ndarray, np.ndarray]]:
    """The clean two-puck collisions between consecutive ``frames`` (T, 22): (step t (frame t-1 -> t), i, j,
    r_i, r_j) for each step where exactly one pair touches, both away from the walls, nothing held; ``r`` is each
    puck's velocity change beyond its damped free motion. ``damped`` (T, 4): the pucks moving with the held
    damping in the step to each frame."""
    out = []
    pucks = puck_view(frames)
    pos, vel = pucks[..., POS], pucks[..., VEL]
    held = frames[:, HELD].max(axis=1) > 0.5
    factor = damping_factors(damped)
    # The steps in which exactly one pair touches and nothing is held, found for all frames at once (a step's own
    # norm and test, elementwise: the same steps as frame by frame, at a 30th of the time over a trial).
    touching = np.linalg.norm(pos[:, _PAIR_I] - pos[:, _PAIR_J], axis=-1) < 2 * PUCK_RADIUS + TOUCH_SLOP  # (T, 6)
    steps = np.flatnonzero((touching.sum(axis=1) == 1) & ~held & ~np.r_[True, held[:-1]])
    for t in steps[steps >= 1]:
        t = int(t)
        pair = int(np.argmax(touching[t]))
        i, j = int(_PAIR_I[pair]), int(_PAIR_J[pair])
        if _near_wall(pos[t - 1 : t + 1, [i, j]]).any():
            continue
        r = vel[t, [i, j]] - factor[t, [i, j], None] * vel[t - 1, [i, j]]
        if np.linalg.norm(r, axis=-1).sum() < MIN_IMPULSE:
            continue
        out.append((t, i, j, r[0], r[1]))
    return out


@dataclass(frozen=True)
class CollisionEvidence:
    """The perceived collisions' sigma-free sums per setup (module doc): ``misfit`` (a / V), ``noise_dot``
    (b / V), ``noise_sq`` (c / V), and how many collisions were read. The noise terms
    are one row per perceiver (K, H), each its own noise draws; the others (H,) are the frames' alone."""

    misfit: np.ndarray
    noise_dot: np.ndarray
    noise_sq: np.ndarray
    collisions: int

    @classmethod
    def empty(cls, n_setups: int, perceivers: int = 1) -> CollisionEvidence:
        noise = np.zeros((perceivers, n_setups))
        return cls(np.zeros(n_setups), noise, noise.copy(), 0)

    def log_likelihood(self, sigma: float) -> np.ndarray:
        """log p(seen | setup) (K, H) up to a constant, for perceptual noise ``sigma``, per perceiver."""
        square = self.misfit + 2.0 * sigma * self.noise_dot + sigma * sigma * self.noise_sq
        return -square / (2.0 * sigma * sigma)


def _damped_time(factors: np.ndarray, frames: np.ndarray, anchor: int) -> np.ndarray:
    """Damped time (in frames) of ``frames`` from frame ``anchor`` (one of them, the end nearest the collision) for
    a puck whose velocity the step into frame ``s`` multiplies by ``factors[s]`` (module doc): its positions are
    ``x_anchor + dt v_anchor tau``. After the anchor ``tau_n = sum_{m<=n} prod_{l<=m} f``; before it, going back,
    ``tau_-n = -sum_{m<n} 1 / prod_{l<m} f``, as the velocity was larger there by the damping it has lost since."""
    tau = np.zeros(len(frames))
    for k, s in enumerate(frames):
        if s > anchor:
            tau[k] = np.cumprod(factors[anchor + 1 : s + 1]).sum()
        elif s < anchor:
            tau[k] = -(1.0 / np.cumprod(np.r_[1.0, factors[s + 2 : anchor + 1][::-1]])).sum()
    return tau


def _speed_kept(factors: np.ndarray, frames: np.ndarray, anchor: int) -> np.ndarray:
    """The frames of a line (sorted, ending or starting at ``anchor``) over which the puck's speed stays within
    LINE_SPEED_KEPT of its speed at ``anchor``, by the damping alone: a free puck keeps all of a 30-frame line
    (0.975 of its speed), a once-held one about 4 frames (it loses a sixth a frame)."""
    lost = np.array([np.prod(factors[min(s, anchor) + 1 : max(s, anchor) + 1]) for s in frames])
    return frames[lost >= LINE_SPEED_KEPT]


def _slope_weights(tau: np.ndarray) -> np.ndarray:
    """The least-squares line's slope weights ``w_s`` over times ``tau`` in frames (velocity = sum w_s x_s)."""
    offsets = tau - tau.mean()
    return offsets / (DT * (offsets**2).sum())


class _ContactTables:
    """Per frame of a growing history: the centres (T, 4, 2) float64, which pairs touch (T, 4, 4), which pucks are
    held (T, 4) and which are in free motion (T, 4: touching nothing, away from the walls, not held). Each frame's
    rows are its own (elementwise), so they are computed once, for the frames added since the last call: the
    history's tables were computed again at every action while a collision waited for its after-lines."""

    def __init__(self) -> None:
        self.pos = np.zeros((0, N_PUCKS, 2))
        self.touching = np.zeros((0, N_PUCKS, N_PUCKS), dtype=bool)
        self.held = np.zeros((0, N_PUCKS), dtype=bool)
        self.clear = np.zeros((0, N_PUCKS), dtype=bool)

    def extended(self, frames: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The tables of ``frames`` (T, 22): the history so far, of which the frames seen before are a prefix."""
        new = frames[len(self.pos) :]
        if len(new):
            pos = puck_view(new)[..., POS].astype(np.float64)
            touching = _gaps(pos) < 2 * PUCK_RADIUS + TOUCH_SLOP
            held = new[:, HELD] > 0.5
            clear = ~(touching.any(axis=2) | _near_wall(pos) | held)
            self.pos, self.touching, self.held, self.clear = (
                np.concatenate([old, rows])
                for old, rows in zip((self.pos, self.touching, self.held, self.clear), (pos, touching, held, clear))
            )
        return self.pos, self.touching, self.held, self.clear


class PerceivedCollisions:
    """The clean two-puck collisions of one world's frames, each read once through perceptual noise.

    :meth:`update` takes the history so far; a collision is read once ``line_frames`` frames after the two pucks
    stop touching are seen. ``log2_masses`` (H, 4): each setup's masses. Each of ``perceivers`` draws its own noise
    on every frame (:class:`CollisionEvidence` keeps a noise row per perceiver).
    """

    def __init__(self, log2_masses: np.ndarray, line_frames: int, rng: np.random.Generator, perceivers: int = 1):
        self.masses = 2.0**log2_masses
        self.line_frames = line_frames
        self.rng = rng
        self.perceivers = perceivers
        #: Per frame and perceiver (T, K, 4, 2): the seen positions' standard noise.
        self.noise = np.zeros((0, perceivers, N_PUCKS, 2))
        self.evidence = CollisionEvidence.empty(len(log2_masses), perceivers)
        self.pending: list[tuple[int, int, int]] = []
        self.read: set[tuple[int, int, int]] = set()
        self.checked = 0  # frames searched for collision steps so far
        self._tables = _ContactTables()

    def update(self, frames: np.ndarray, damped: np.ndarray) -> None:
        """Find the collisions in the new ``frames`` (T, 22, the world's frames so far; ``damped`` (T, 4) as
        :func:`collision_steps`'s) and read each one whose after-lines are seen."""
        new = len(frames) - len(self.noise)
        self.noise = np.concatenate([self.noise, self.rng.standard_normal((new, self.perceivers, N_PUCKS, 2))])
        first = max(self.checked - 1, 0)
        for t, i, j, _, _ in collision_steps(frames[first:], damped[first:]):
            self.pending.append((first + t, i, j))
        self.checked = len(frames)
        if not self.pending:  # nothing to read: skip the contact tables over the whole history (every action)
            return
        pos, touching, held, clear = self._tables.extended(frames)
        waiting = []
        factors = damping_factors(damped)
        for t, i, j in self.pending:
            run = np.flatnonzero(~touching[:, i, j])
            before, after = run[run < t], run[run > t]
            if not len(after) or after[0] + self.line_frames > len(frames):
                waiting.append((t, i, j))  # the pucks still touch, or the after-lines are not all seen yet
                continue
            start = before[-1] + 1 if len(before) else 0
            key = (start, i, j)
            if key in self.read:
                continue
            self.read.add(key)
            others = [k for k in range(N_PUCKS) if k not in (i, j)]
            during = slice(start, after[0])
            if touching[during][:, [i, j]][:, :, others].any() or _near_wall(pos[during, [i, j]]).any():
                continue  # a third puck or a wall took part: momentum is not the pair's alone
            if held[during][:, [i, j]].any():
                continue
            self._read(pos, clear, factors, (start, t, int(after[0])), i, j)
        self.pending = waiting

    def _line(self, clear: np.ndarray, puck: int, first: int, step: int) -> np.ndarray:
        """Up to ``line_frames`` consecutive clear frames of ``puck`` from ``first`` on, going by ``step``."""
        frames = []
        s = first
        while 0 <= s < len(clear) and len(frames) < self.line_frames and clear[s, puck]:
            frames.append(s)
            s += step
        return np.array(sorted(frames), dtype=np.int64)

    def _read(
        self, pos: np.ndarray, clear: np.ndarray, factors: np.ndarray, span: tuple[int, int, int], i: int, j: int
    ) -> None:
        """Add a collision to the evidence (module doc): ``span`` is (start, step, end), the pucks touching in frames
        [start, end) and the impulse in the step into frame ``step``; ``factors`` (T, 4) each step's damping."""
        start, step, end = span
        change, noise, spread = [], [], []
        for puck in (i, j):
            f = factors[:, puck]
            before = _speed_kept(f, self._line(clear, puck, start - 1, -1), start - 1)
            after = _speed_kept(f, self._line(clear, puck, end, 1), end)
            if min(len(before), len(after)) < MIN_LINE_FRAMES:
                return
            # Each line's velocity at its end nearest the collision, carried by the damping to the impulse's step.
            w_before = _slope_weights(_damped_time(f, before, start - 1)) * np.prod(f[start : step + 1])
            w_after = _slope_weights(_damped_time(f, after, end)) / np.prod(f[step + 1 : end + 1])
            change.append(w_after @ pos[after, puck] - w_before @ pos[before, puck])
            # (K, 2): each perceiver's noise on this puck's velocity change
            noise.append(
                np.einsum("s,skd->kd", w_after, self.noise[after, :, puck])
                - np.einsum("s,skd->kd", w_before, self.noise[before, :, puck])
            )
            spread.append((w_before**2).sum() + (w_after**2).sum())
        w_i = self.masses[:, i] / (self.masses[:, i] + self.masses[:, j])
        w_j = 1.0 - w_i
        balance = w_i[:, None] * change[0] + w_j[:, None] * change[1]  # (H, 2)
        balance_noise = w_i[None, :, None] * noise[0][:, None] + w_j[None, :, None] * noise[1][:, None]  # (K, H, 2)
        variance = w_i**2 * spread[0] + w_j**2 * spread[1]
        e = self.evidence
        self.evidence = CollisionEvidence(
            e.misfit + (balance**2).sum(axis=1) / variance,
            e.noise_dot + (balance[None] * balance_noise).sum(axis=-1) / variance,
            e.noise_sq + (balance_noise**2).sum(axis=-1) / variance,
            e.collisions + 1,
        )
