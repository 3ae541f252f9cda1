"""The incremental posterior over setups: feed it frames, read probabilities, marginals and entropy.

Likelihood by simulation (:mod:`physlearn.observer.replay`): from the observed state at the start of each
segment of K frames, every hypothesis is replayed with the observed cursor path and held puck, and each
simulated puck position is scored against the seen one with independent Gaussian noise sigma per
coordinate::

    log p(seen | h) = -sum_t ||seen_t - sim_t(h)||^2 / (2 sigma^2) + const.

With perception noise on, ``seen = frame + sigma z`` with z standard normal, so the squared error splits
into ``A_h - 2 sigma B_h + sigma^2 |z|^2`` with ``A_h = sum |sim - frame|^2`` and ``B_h = sum z . (sim -
frame)``. The object keeps A and B (two floats per hypothesis), not the seen positions, so the posterior
for any sigma (with the same noise draw) is one expression: the sigma sweep of the calibration costs no
extra simulation. The prior is uniform over the hypotheses.

:meth:`Posterior.update` takes one action's frames (or any number) and returns the drop in entropy they
caused: the information-gain reward, ready for a rollout.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from physlearn.errors import InputError
from physlearn.observer.config import ObserverConfig
from physlearn.observer.hypotheses import N_FORCE_VALUES, N_HEAVY_VALUES, HypothesisSpace, full_space, setup_codes
from physlearn.observer.replay import HypothesisWorlds
from physlearn.world.constants import N_PUCKS
from physlearn.world.frame_checks import check_frame_values, check_real
from physlearn.world.layout import FRAME_SIZE, POS, puck_view
from physlearn.world.setups import HEAVY_CHOICES, WorldSetup


def check_frames(frames: np.ndarray, field: str = "frames") -> np.ndarray:
    """Frames (T, 22) as float64; wrong shapes, complex or non-finite values and values no world makes
    (:func:`~physlearn.world.frame_checks.check_frame_values`) are an :class:`InputError`."""
    frames = np.asarray(frames)
    if frames.ndim != 2 or frames.shape[1] != FRAME_SIZE:
        raise InputError(field, f"must have shape (T, {FRAME_SIZE}), got {frames.shape}")
    if not np.issubdtype(frames.dtype, np.number):
        raise InputError(field, f"must be numbers, got dtype {frames.dtype}")
    check_real(frames, field)
    frames = frames.astype(np.float64)
    bad = np.argwhere(~np.isfinite(frames))
    if len(bad):
        raise InputError(f"{field}[{bad[0][0]}]", f"column {bad[0][1]} is not finite ({frames[tuple(bad[0])]})")
    check_frame_values(frames, field)
    return frames


@dataclass(frozen=True)
class Evidence:
    """The sufficient statistics after some frames: ``sq_error`` (A) and ``noise_dot`` (B) per hypothesis."""

    sq_error: np.ndarray
    noise_dot: np.ndarray
    frames_scored: int


def log_posterior_from(evidence: Evidence, sigma: float, noise_scale: float) -> np.ndarray:
    """Normalised log posterior (H,) for likelihood noise ``sigma`` and seen-position noise ``noise_scale``; with
    one ``noise_dot`` row per perceiver (K, H) (independent noise draws on the same frames), one posterior each
    (K, H)."""
    log_like = -(evidence.sq_error - 2.0 * noise_scale * evidence.noise_dot) / (2.0 * sigma * sigma)
    return normalised(log_like)


def normalised(log_like: np.ndarray) -> np.ndarray:
    """Log likelihoods (..., H) less their log sum over the last axis: a log posterior under the uniform prior."""
    return log_like - np.logaddexp.reduce(log_like, axis=-1, keepdims=True)


def entropy_of(log_post: np.ndarray) -> float:
    """Entropy in nats of a normalised log distribution over the last axis; for several (K, H), one per
    perceiver, their mean (a perceiver's expected entropy)."""
    p = np.exp(log_post)
    return float(-(p * np.where(p > 0, log_post, 0.0)).sum(axis=-1).mean())


def marginals_of(log_post: np.ndarray, space: HypothesisSpace) -> tuple[np.ndarray, np.ndarray]:
    """Pair-force marginals (6, 3) in STRENGTH_VALUES order and the heavy marginal (5,) in HEAVY_CHOICES order; for
    a posterior per perceiver (K, H), theirs (K, 6, 3) and (K, 5)."""
    if log_post.ndim > 1:
        per = [marginals_of(row, space) for row in log_post]
        return np.stack([f for f, _ in per]), np.stack([h for _, h in per])
    p = np.exp(log_post)
    forces = np.stack(
        [
            np.bincount(space.force_codes[:, k], weights=p, minlength=N_FORCE_VALUES)
            for k in range(space.force_codes.shape[1])
        ]
    )
    heavy = np.bincount(space.heavy_codes, weights=p, minlength=N_HEAVY_VALUES)
    return forces, heavy


@dataclass(frozen=True)
class Judgement:
    """What the posterior says about one trial, and how it fares against the truth when known."""

    map_setup: WorldSetup
    entropy: float
    force_marginals: np.ndarray
    heavy_marginal: np.ndarray
    p_true: float | None = None
    force_correct: np.ndarray | None = None
    mass_correct: bool | None = None
    #: The probability each pair's marginal gives its true force (6,), and the heavy marginal the true heavy.
    p_true_force: np.ndarray | None = None
    p_true_heavy: float | None = None

    @property
    def force_answers(self) -> np.ndarray:
        """The answer to each pair question: the value its marginal makes most probable (codes)."""
        return self.force_marginals.argmax(axis=1)

    @property
    def heavy_answer(self) -> str:
        return HEAVY_CHOICES[int(self.heavy_marginal.argmax())]


def judge(log_post: np.ndarray, space: HypothesisSpace, truth: WorldSetup | None = None) -> Judgement:
    """MAP setup, entropy and marginals; with ``truth``, p(truth) and the per-question MAP's correctness.

    A question's answer is its marginal's most probable value (the Bayes-optimal answer to that question
    alone), not the joint MAP setup's value.
    """
    forces, heavy = marginals_of(log_post, space)
    common = {
        "map_setup": space.setups[int(log_post.argmax())],
        "entropy": entropy_of(log_post),
        "force_marginals": forces,
        "heavy_marginal": heavy,
    }
    if truth is None:
        return Judgement(**common)
    force_codes, heavy_code = setup_codes(truth)
    try:
        p_true = float(np.exp(log_post[space.index(truth)]))
    except ValueError:
        p_true = 0.0
    return Judgement(
        **common,
        p_true=p_true,
        force_correct=forces.argmax(axis=1) == force_codes,
        mass_correct=bool(heavy.argmax() == heavy_code),
        p_true_force=forces[np.arange(len(force_codes)), force_codes],
        p_true_heavy=float(heavy[heavy_code]),
    )


class Posterior:
    """The posterior over ``space`` (default: all 3,645 setups), updated frame by frame.

    Feed frames in order with :meth:`observe` (any chunking gives the same result). The first frame only
    sets the state; every later frame is scored.
    """

    def __init__(self, config: ObserverConfig | None = None, space: HypothesisSpace | None = None):
        self.config = config or ObserverConfig()
        self.config.validate()
        self.space = space or full_space()
        self.worlds = HypothesisWorlds(self.space)
        self.rng = np.random.default_rng(self.config.seed)
        self.sq_error = np.zeros(len(self.space))
        self.noise_dot = np.zeros(len(self.space))
        self.frames_seen = 0
        self._since_restart = 0

    @property
    def frames_scored(self) -> int:
        return max(self.frames_seen - 1, 0)

    @property
    def noise_scale(self) -> float:
        """The noise on the seen positions: sigma, or 0 when the frames carry their own."""
        return self.config.sigma if self.config.perception_noise else 0.0

    def observe(self, frames: np.ndarray) -> None:
        """Take the next frames (n, 22) of the trial."""
        frames = check_frames(frames)
        for frame in frames:
            if self.frames_seen == 0:
                self.worlds.restart(frame, first=True)
            else:
                self._score(self.worlds.follow(frame), puck_view(frame)[:, POS])
                self._since_restart += 1
                if self._since_restart == self.config.segment_frames:
                    self.worlds.restart(frame)
                    self._since_restart = 0
            self.frames_seen += 1

    def _score(self, simulated: np.ndarray, seen: np.ndarray) -> None:
        error = (simulated - seen).reshape(len(self.space), 2 * N_PUCKS)
        self.sq_error += np.einsum("hk,hk->h", error, error)
        if self.config.perception_noise:
            self.noise_dot += error @ self.rng.standard_normal(2 * N_PUCKS)

    def evidence(self) -> Evidence:
        """A copy of the sufficient statistics so far (for sweeps over sigma)."""
        return Evidence(self.sq_error.copy(), self.noise_dot.copy(), self.frames_scored)

    def log_probabilities(self, sigma: float | None = None) -> np.ndarray:
        """Normalised log posterior (H,); ``sigma`` other than the config's re-scores the same noise draw."""
        sigma = self.config.sigma if sigma is None else sigma
        noise = sigma if self.config.perception_noise else 0.0
        return log_posterior_from(Evidence(self.sq_error, self.noise_dot, self.frames_scored), sigma, noise)

    def entropy(self) -> float:
        return entropy_of(self.log_probabilities())

    def update(self, frames: np.ndarray) -> float:
        """Observe ``frames`` and return the entropy drop (nats) they caused: the information-gain reward."""
        before = self.entropy()
        self.observe(frames)
        return before - self.entropy()

    def judge(self, truth: WorldSetup | None = None) -> Judgement:
        return judge(self.log_probabilities(), self.space, truth)


def observe_trial(
    frames: np.ndarray, config: ObserverConfig | None = None, space: HypothesisSpace | None = None
) -> Posterior:
    """The posterior after all of one trial's frames (T, 22)."""
    posterior = Posterior(config, space)
    posterior.observe(frames)
    return posterior
