"""The learned observer through people's perceptual noise: free-step rollouts over segments, as the ideal observer.

The ideal observer (:mod:`physlearn.observer.posterior`) sees each puck position through Gaussian noise ``sigma``
(1.5 m, calibrated to people) and scores replays of every setup, restarted from the observed state every 30 frames.
A one-step likelihood under that noise would see nothing (a frame's force moves a puck by micrometres), so this
observer does what the ideal one does with the conditioned model's free step in place of the simulator: every
``segment_frames`` frames, from the exact frame (the observer's running estimate of the state, as the ideal
observer's replays start from the frames as given), it rolls out the free step with each of the 3,645 setups' z and
scores the predicted positions against the seen ones. With ``seen = frame + sigma eps`` the squared error splits
into the noise-free error and a term in the noise (:func:`physlearn.observer.posterior.log_posterior_from`), so the
evidence is kept as the same two sums the ideal observer keeps.

A segment starts at the first frame from which the motion is free and runs ``segment_frames`` frames or up to its
first window not in free motion (a contact or a held puck: the free step knows no collisions), so this observer
sees fewer frames than the ideal one, which replays contacts too. Four additions read what an experiment shows
(docs/perceiving.md), each a flag of :class:`~physlearn.inference.config.SegmentConfig`, all on by default:

- ``held``: a segment goes on while a puck is held (only a wall or puck contact ends it). Without ``held_mass`` the
  held puck moves as seen (it follows the cursor, which the observer sees): at each rolled step its state is the
  frame's, the other pucks are rolled by the free step under each setup (feeling the held puck's pair forces where
  it is, with the held damping once they have been held,
  :meth:`~physlearn.inference.history.FrameHistory.damped`), and only they are scored (the held puck's error is
  zero). Encroaching, holding one puck near another, then shows the forces.
- ``held_mass`` (with ``held``): the held puck is rolled and scored too. After each frame the world pulls it toward
  the cursor by an impulse of ``DRAG_IMPULSE_GAIN`` per metre, so its velocity changes by that over its mass: the
  rollout gives it that pull under each setup's masses (:class:`~physlearn.inference.rollout.Pull`), from the seen
  cursor and its rolled position. Holding, dragging or shaking a puck then shows its mass, as people's shaking does
  (measured on the headroom plays: docs/perceiving.md).
- ``collisions``: each clean two-puck collision is read through the noise by the momentum balance of velocities
  fitted to the seen positions on each side (:mod:`physlearn.inference.collisions`, whose docstring derives it).
- ``contacts``: a contact ends a segment only for the pucks that touch. A segment rolls and scores the pucks that
  touch nothing at its first step (:attr:`~physlearn.inference.history.FrameHistory.puck_untouched`) and drives the
  others by the frames, as a held puck is without ``held_mass``; it ends where one of the rolled pucks touches
  something. Without
  it one puck resting against a wall hid every other puck.

The evidence is kept as sigma-free sums (:meth:`SegmentObserver.evidence`), so a calibration scores every sigma
from one pass. z is the posterior mean, the judgements the marginals' most probable answers, ``uncertainty()`` the
entropy in nats; the model's own world follows the posterior mean.

**Perceivers.** One perceiver's reading of a trial carries its own draw of the perceptual noise, and on one trial
that draw moves the posterior a great deal (measured: on the judge's force trials, 50-60% of the variance over
trials of a passive reading's log score of the asked answer is the noise draw's, and nearly all of an
encroaching agent's; docs/perceiving.md). ``perceivers: K`` reads the same frames as K perceivers at once: the
rollouts and their errors are shared, each perceiver draws its own noise (for the segments and the collisions),
so the evidence keeps one noise term per perceiver, the posterior is one per perceiver (K, 3645), and z, the
uncertainty and every score of the judgement are the perceivers' means (as people's accuracy is the mean over
participants). The mean's expectation is one perceiver's, so the calibration to people holds; its spread over
trials is what the frames hold, less the noise's share.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from numba import njit

from physlearn.data.windows import INPUT_FRAMES
from physlearn.inference.collisions import CollisionEvidence, PerceivedCollisions
from physlearn.inference.config import SegmentConfig
from physlearn.inference.history import FrameHistory
from physlearn.inference.ideal import PosteriorReadings
from physlearn.inference.rollout import Pull, SetupRollout
from physlearn.models.relational import RelationalPredictor
from physlearn.models.world_latent import MASSES, all_latents, body_masses
from physlearn.observer.hypotheses import full_space
from physlearn.observer.posterior import Evidence, log_posterior_from, normalised
from physlearn.world.constants import DRAG_IMPULSE_GAIN, N_PUCKS
from physlearn.world.layout import CURSOR, HELD, POS, puck_view


@dataclass(frozen=True)
class SegmentEvidence:
    """What the perceiving learner has read, as sigma-free sums: the segments' positions and the collisions."""

    positions: Evidence
    collisions: CollisionEvidence

    def log_posterior(self, sigma: float, collision_sigma: float | None = None) -> np.ndarray:
        """The normalised log posterior (3645,) for perceptual noise ``sigma`` on every seen position, the collisions
        seen through ``collision_sigma`` (default: the same ``sigma``, one perceptual noise); with several
        perceivers, one per perceiver (K, 3645)."""
        log_post = log_posterior_from(self.positions, sigma, sigma)
        if self.collisions.collisions:
            log_like = log_post + self.collisions.log_likelihood(sigma if collision_sigma is None else collision_sigma)
            log_post = normalised(log_like)
        return log_post[0] if log_post.ndim == 2 and len(log_post) == 1 else log_post


@njit(cache=True)
def segment_sums(predicted: np.ndarray, seen: np.ndarray, noise: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A segment's evidence: the squared errors' sum (H,) and each perceiver's noise dot (K, H) of the predicted
    positions ``predicted`` (k, 4, 2, H) against ``seen`` (k + 1, 4, 4) float32, with ``noise`` (K, k, 8).

    The errors are float32 differences taken to float64, and each sum runs frame by frame, puck coordinates
    within, as :func:`segment_sums_reference`'s numpy reductions on its layout do, so the sums are theirs to the
    bit (tests/inference/test_rollout.py) without the (H, k, 8) float64 copy and its strided einsum."""
    k, n_pucks, _, setups = predicted.shape
    perceivers = noise.shape[0]
    sq_error = np.zeros(setups)
    noise_dot = np.zeros((perceivers, setups))
    error = np.empty(setups)
    for t in range(k):
        for i in range(n_pucks):
            for c in range(2):
                target = seen[t + 1, i, c]
                for h in range(setups):
                    error[h] = np.float64(predicted[t, i, c, h] - target)
                    sq_error[h] += error[h] * error[h]
                for n in range(perceivers):
                    draw = noise[n, t, 2 * i + c]
                    for h in range(setups):
                        noise_dot[n, h] += error[h] * draw
    return sq_error, noise_dot


def segment_sums_reference(predicted: np.ndarray, seen: np.ndarray, noise: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`segment_sums` by tensor and numpy reductions (the segment observer's until wave 16): its reference."""
    k, setups = len(predicted), predicted.shape[-1]
    predicted = torch.from_numpy(predicted).permute(3, 0, 1, 2)  # (H, k, 4, 2)
    error = (predicted - torch.from_numpy(seen)[1:, :, POS]).reshape(setups, k, -1).double().numpy()
    return (error**2).sum(axis=(1, 2)), np.einsum("hkd,nkd->nh", error, noise)


class SegmentObserver(PosteriorReadings):
    """The noisy-segment posterior over setups (:class:`~physlearn.inference.base.WorldInference`)."""

    def __init__(
        self,
        model: RelationalPredictor,
        weights: torch.Tensor,
        config: SegmentConfig | None = None,
        reference: bool = False,
    ):
        self.model = model
        #: Score by the straightforward tensor code (:meth:`SetupRollout.roll_segment_stepwise`,
        #: :func:`segment_sums_reference`) that the compiled path must match to the bit: for tests and the bench.
        self.reference = reference
        self.config = config or SegmentConfig()
        self.space = full_space()
        self.latents = torch.from_numpy(all_latents().copy())
        #: The free step under every setup at once (the model's ``free_step``, setups last).
        self.rollout = SetupRollout(self.latents)
        #: (4, H) each puck's body mass under each setup (the held puck's answer to the cursor's pull).
        self.body_masses = body_masses(self.latents).T.contiguous().numpy()
        self.reset()

    def reset(self) -> None:
        #: (sigma, log posterior) of the evidence so far, or None: :meth:`log_probabilities`'s cache.
        self._log_posterior: tuple[float, np.ndarray] | None = None
        self.history = FrameHistory()
        self.frames_seen = 0
        self.rng = np.random.default_rng(self.config.seed)
        self.sq_error = np.zeros(len(self.space))
        #: Per perceiver (K, H): its noise draws' dot with the errors (module doc).
        self.noise_dot = np.zeros((self.config.perceivers, len(self.space)))
        self.frames_scored = 0
        #: The frame the next segment's rollouts start from (its last input frame).
        self.next_start = INPUT_FRAMES - 1
        log2_masses = all_latents()[:, MASSES].astype(np.float64)
        #: The collisions' own noise draws (per frame), apart from the segments' stream.
        self.collisions = PerceivedCollisions(
            log2_masses,
            self.config.collision_frames,
            np.random.default_rng([self.config.seed, 1]),
            self.config.perceivers,
        )
        self.model.set_world(None)

    def observe(self, frames: np.ndarray) -> None:
        self._log_posterior = None  # the evidence is about to change
        self.history.append(frames)
        self.frames_seen = len(self.history)
        k, last = self.config.segment_frames, len(self.history) - 1
        rollable = self._rollable()
        while self.next_start < last:
            start = self.next_start
            scored_pucks = rollable[start + 1]
            free = rollable[start + 1 : min(start + k, last) + 1][:, scored_pucks].all(axis=1)
            if not scored_pucks.any():  # no rollout can start here: try the next frame
                self.next_start += 1
                continue
            if free.all() and len(free) < k:
                break  # free so far but not yet a whole segment: wait for the next frames
            scored = len(free) if free.all() else int(np.argmin(free))  # up to its first window not in free motion
            self._score(start, scored, ~scored_pucks)
            self.next_start = start + scored
        if self.config.collisions:
            held = self.history.held_so_far
            self.collisions.update(self.history.frames, held[np.maximum(np.arange(len(held)) - 1, 0)])
        self.model.set_world(torch.from_numpy(self.z))

    def _rollable(self) -> np.ndarray:
        """(T, 4) bool: the pucks a segment may roll and score through the window ending at each frame.

        Without ``contacts`` a segment needs every puck rollable (free, or with ``held`` untouched), so a row is
        all true or all false; with it, each puck that touches nothing is rollable on its own.
        """
        if self.config.contacts:
            return self.history.puck_untouched
        whole = self.history.untouched if self.config.held else self.history.free
        return np.repeat(whole[:, None], N_PUCKS, axis=1)

    @torch.no_grad()
    def _score(self, start: int, k: int, driven: np.ndarray) -> None:
        """Roll every setup's free step ``k`` frames from frame ``start`` and add the seen positions' evidence;
        ``driven`` (4,) bool: the pucks that move as seen throughout (in contact), besides those held.

        Only the pucks' state is rolled (the free step reads nothing else), from the frame's, setups last
        (:class:`~physlearn.inference.rollout.SetupRollout`); every setup shares the frames' damping."""
        window = self.history.frames[start : start + k + 1]
        seen = puck_view(window).copy()  # (k + 1, 4, 4)
        # Without held and contacts a segment holds no held puck and drives none, so these change nothing there.
        held = window[:, HELD] > 0.5
        damped = self.history.damped(np.arange(start + 1, start + k + 1))  # (k, 4), per step
        if self._reads_held_mass:  # the held pucks are pulled toward the cursor and rolled; the driven move as seen
            moved = np.broadcast_to(driven, (k, N_PUCKS))
            pull = Pull(held[:k], window[:k, CURSOR], self.body_masses, DRAG_IMPULSE_GAIN)
        else:  # the held pucks move as seen, as the driven ones do
            moved, pull = driven | held[:k] | held[1:], None
        roll = self.rollout.roll_segment_stepwise if self.reference else self.rollout.roll_segment
        predicted = roll(seen, damped, moved, pull)
        noise = self.rng.standard_normal((self.config.perceivers, k, 2 * N_PUCKS))  # each perceiver's own draws
        sq_error, noise_dot = (segment_sums_reference if self.reference else segment_sums)(predicted, seen, noise)
        self.sq_error += sq_error
        self.noise_dot += noise_dot
        self.frames_scored += k

    @property
    def _reads_held_mass(self) -> bool:
        """Whether held pucks are rolled under the cursor's pull and scored (``held_mass``, which needs ``held``)."""
        return self.config.held and self.config.held_mass

    @property
    def collisions_read(self) -> int:
        """How many collisions the observer has read (0 unless ``collisions``)."""
        return self.collisions.evidence.collisions

    def evidence(self) -> SegmentEvidence:
        """What the observer has read so far, as sigma-free sums (copies): any sigma's posterior is
        ``evidence().log_posterior(sigma)``."""
        noise_dot = self.noise_dot[0] if self.config.perceivers == 1 else self.noise_dot  # (H,) or (K, H)
        positions = Evidence(self.sq_error.copy(), noise_dot.copy(), self.frames_scored)
        return SegmentEvidence(positions, self.collisions.evidence)

    def log_probabilities(self) -> np.ndarray:
        """The normalised log posterior (3645,) over the setups (``full_space`` order); with several perceivers,
        each one's (K, 3645). Computed once per ``observe`` (and sigma), a copy each call: z, the uncertainty and
        the judgement all read it, and ``observe`` sets the model's world from z (its log-sum-exp over the setups
        was a tenth of an experimenter's play)."""
        sigma = self.config.sigma
        if self._log_posterior is None or self._log_posterior[0] != sigma:
            self._log_posterior = (sigma, self.evidence().log_posterior(sigma))
        return self._log_posterior[1].copy()
