"""Rewards about the world's hidden properties, from the learner itself: the experimenter's reward kinds.

Each kind is a :class:`RewardSignal` over the M worlds an experimenter plays. ``begin`` starts a world's episode
(its learner has seen the opening frames, at the prior before them); ``reward`` feeds the learner one action's
frames and returns what they were worth. A question (:mod:`physlearn.experimenter.questions`) directs a world's
reward to that question only.

* ``id_progress``: identification progress, the drop in the learner's posterior entropy over the setups that the
  newest frames cause (nats). On a question: the drop in the entropy of that question's marginal.
* ``gamma_progress``: Kim et al. 2020's gamma-progress on the predictor's loss. The part of the learner that
  learns within a world is its z, so the "old model" is a decaying mix of its past z (``z_old <- gamma z_old +
  (1 - gamma) z``), and the reward is the newest windows' loss under ``z_old`` minus under the current z. On a
  question: only that question's entries of z are taken from ``z_old``.
* ``loss``: the dissertation's loss (prediction-error curiosity), with z as the part of the learner that learns
  within a world: the newest windows' loss under the z before the learner updates on them. A noisy TV pays it for
  ever. It has no question-directed form (a prediction error is not about one question): refused.
* ``loss_drop``: the dissertation's loss drop, the newest windows' loss under the z before the frames minus under
  the z after. That is ``gamma_progress`` at gamma 0 (the old z is the last one), and is built as such; on a
  question, only that question's entries of z are taken from before, as gamma_progress does.
* ``info_gain``: the ideal observer's entropy drop (the simulator as the likelihood, perceptual noise; Li et al.
  2019's reward), the upper reference, on a pruned space that holds the true setup
  (:func:`physlearn.observer.play.hypothesis_sample`); on a question, its marginal's.

The loss kinds score the learned observer's windows (``learner.observer.windows``, the free step by default) with
either learner method: the perceiving learner (``segments``) only supplies its z. The active-learning ``loss`` and
``loss_drop`` (:mod:`physlearn.training.intrinsic`) are the same rewards over a predictor that trains on the
world's frames.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import torch

from physlearn.config import option
from physlearn.data.windows import INPUT_FRAMES
from physlearn.errors import InputError
from physlearn.experimenter.learner import FrozenLearner
from physlearn.experimenter.questions import MASS, QUESTIONS, question_entropy
from physlearn.inference.likelihood import predict, scored_targets
from physlearn.models.lstm import weighted_loss
from physlearn.models.world_latent import MASSES
from physlearn.observer.config import ObserverConfig
from physlearn.observer.play import hypothesis_sample
from physlearn.observer.posterior import Posterior
from physlearn.world.setups import WorldSetup

REWARD_KINDS = ("id_progress", "gamma_progress", "loss", "loss_drop", "info_gain")
#: ``reward.baseline``: none (the signal is paid as it is) or passive (minus a passive twin's, :mod:`.baseline`).
BASELINES = ("none", "passive")
#: The kinds with no question-directed form (module doc).
UNDIRECTED_KINDS = ("loss",)


@dataclass
class RewardConfig:
    """What the experimenter is rewarded by (module doc of :mod:`physlearn.experimenter.rewards`)."""

    kind: str = option(
        "id_progress",
        "id_progress: the drop in the learner's posterior entropy; gamma_progress: the loss under a decaying mix "
        "of the learner's past z minus under its z (Kim et al. 2020); loss: the newest windows' loss under the z "
        "before them (prediction error; no question form); loss_drop: their loss under the z before minus after "
        "(gamma_progress at gamma 0); info_gain: the ideal observer's entropy drop (the upper reference)",
        choices=REWARD_KINDS,
    )
    scale: float = option(1.0, "the reward is this times the signal", min=0.0)
    gamma: float = option(0.9, "gamma_progress: the old z's decay per action", min=0.0, max=1.0)
    info_gain_hypotheses: int = option(
        64, "info_gain: setups each world's posterior weighs, the true one included (0: all 3,645)", min=0, max=3645
    )
    observer: ObserverConfig = option(ObserverConfig(), "info_gain: the ideal observer (perceptual noise, segments)")
    baseline: str = option(
        "none",
        "none: the signal is paid as it is; passive: minus what a passive twin (the same world from the same start, "
        "the cursor never moving) earns for the same action, so only what the play adds over watching is paid "
        "(physlearn.experimenter.baseline; twice the simulation and learner reads)",
        choices=BASELINES,
    )


class RewardSignal(Protocol):
    """One reward kind over M worlds."""

    def begin(self, world: int, inference, setup: WorldSetup, question: str | None) -> None:
        """A new episode in ``world``: ``inference`` has seen its opening frames."""

    def reward(self, world: int, inference, frames: np.ndarray) -> float:
        """Feed ``inference`` one action's frames (5, 22); the action's reward."""


def learner_uncertainty(inference, question: str | None) -> float:
    """The learner's entropy (nats) about ``question`` (None: about the whole setup)."""
    if question is None:
        return float(inference.uncertainty())
    return question_entropy(inference.log_probabilities(), inference.space, question)


class IdentificationProgress:
    """``id_progress``: the learner's own entropy drop (module doc)."""

    def __init__(self, n_worlds: int, scale: float = 1.0):
        self.scale = scale
        self.questions: list[str | None] = [None] * n_worlds
        self.last = np.zeros(n_worlds)

    def begin(self, world: int, inference, setup: WorldSetup, question: str | None) -> None:
        self.questions[world] = question
        self.last[world] = learner_uncertainty(inference, question)

    def reward(self, world: int, inference, frames: np.ndarray) -> float:
        inference.observe(frames)
        now = learner_uncertainty(inference, self.questions[world])
        drop, self.last[world] = self.last[world] - now, now
        return self.scale * drop


def question_entries(question: str | None) -> slice | int | None:
    """The entries of z a question asks about (None: all)."""
    if question is None:
        return None
    return MASSES if question == MASS else QUESTIONS.index(question) - 1


@torch.no_grad()
def newest_window_losses(learner: FrozenLearner, inference, seen: int, zs) -> list[float] | None:
    """The mean loss of the windows ending at frames ``seen`` onwards (those the learner's windows score), under
    each z of ``zs``; None where no such window is scored (all in contact, say)."""
    history, windows = inference.history, learner.config.observer.windows
    targets = scored_targets(history, np.arange(max(seen, INPUT_FRAMES), len(history)), windows)
    if len(targets) == 0:
        return None
    x, y = history.windows(targets)
    inputs, target = torch.from_numpy(x), torch.from_numpy(y)
    free, damped = torch.from_numpy(history.free[targets]), torch.from_numpy(history.damped(targets))
    losses = []
    for z in zs:
        pred = predict(learner.model, inputs, torch.from_numpy(z), free, windows, damped)
        losses.append(weighted_loss(pred, target, learner.weights, reduce=False).mean().item())
    return losses


class GammaProgress:
    """``gamma_progress``: the newest windows' loss under the decaying mix of past z minus under z (module doc);
    at gamma 0, ``loss_drop``."""

    def __init__(self, n_worlds: int, learner: FrozenLearner, gamma: float, scale: float = 1.0):
        self.learner = learner
        self.gamma = gamma
        self.scale = scale
        self.questions: list[str | None] = [None] * n_worlds
        self.z_old: list[np.ndarray | None] = [None] * n_worlds

    def begin(self, world: int, inference, setup: WorldSetup, question: str | None) -> None:
        self.questions[world] = question
        self.z_old[world] = inference.z.copy()

    def reward(self, world: int, inference, frames: np.ndarray) -> float:
        seen = inference.frames_seen
        inference.observe(frames)
        z_new = inference.z
        z_old = z_new.copy()
        entries = question_entries(self.questions[world])
        if entries is None:
            z_old = self.z_old[world].copy()
        else:
            z_old[entries] = self.z_old[world][entries]
        self.z_old[world] = self.gamma * self.z_old[world] + (1.0 - self.gamma) * z_new
        losses = newest_window_losses(self.learner, inference, seen, (z_old, z_new))
        return 0.0 if losses is None else self.scale * (losses[0] - losses[1])


class PredictionLoss:
    """``loss``: the newest windows' loss under the z before the learner updates on them (module doc)."""

    def __init__(self, learner: FrozenLearner, scale: float = 1.0):
        self.learner = learner
        self.scale = scale

    def begin(self, world: int, inference, setup: WorldSetup, question: str | None) -> None:
        if question is not None:
            raise InputError("questions", NO_QUESTION_FORM)

    def reward(self, world: int, inference, frames: np.ndarray) -> float:
        seen, z_before = inference.frames_seen, inference.z.copy()
        inference.observe(frames)
        losses = newest_window_losses(self.learner, inference, seen, (z_before,))
        return 0.0 if losses is None else self.scale * losses[0]


class IdealInfoGain:
    """``info_gain``: the ideal observer's entropy drop on a pruned space holding the true setup (module doc)."""

    def __init__(self, n_worlds: int, config: ObserverConfig, hypotheses: int, scale: float = 1.0, seed: int = 0):
        self.config = config
        self.hypotheses = hypotheses
        self.scale = scale
        self.rng = np.random.default_rng(seed)
        self.questions: list[str | None] = [None] * n_worlds
        self.posteriors: list[Posterior | None] = [None] * n_worlds
        self.last = np.zeros(n_worlds)

    def begin(self, world: int, inference, setup: WorldSetup, question: str | None) -> None:
        seed = int(self.rng.integers(2**31))  # each episode its own pruned space and perceptual noise
        space = hypothesis_sample(setup, self.hypotheses, seed)
        posterior = Posterior(dataclasses.replace(self.config, seed=seed), space)
        posterior.observe(inference.history.frames)
        self.posteriors[world], self.questions[world] = posterior, question
        self.last[world] = question_entropy(posterior.log_probabilities(), space, question)

    def reward(self, world: int, inference, frames: np.ndarray) -> float:
        inference.observe(frames)
        posterior = self.posteriors[world]
        posterior.observe(frames)
        now = question_entropy(posterior.log_probabilities(), posterior.space, self.questions[world])
        drop, self.last[world] = self.last[world] - now, now
        return self.scale * drop


#: Why ``loss`` refuses a question.
NO_QUESTION_FORM = (
    "reward.kind=loss has no question-directed form (a prediction error is not about one question): "
    "use questions=none, or loss_drop"
)


def build_reward(config: RewardConfig, n_worlds: int, learner: FrozenLearner, seed: int = 0) -> RewardSignal:
    """The reward signal ``config.kind`` names, for ``n_worlds`` worlds of ``learner``."""
    if config.kind == "id_progress":
        return IdentificationProgress(n_worlds, config.scale)
    if config.kind == "gamma_progress":
        return GammaProgress(n_worlds, learner, config.gamma, config.scale)
    if config.kind == "loss_drop":
        return GammaProgress(n_worlds, learner, gamma=0.0, scale=config.scale)  # the old z: the one before
    if config.kind == "loss":
        return PredictionLoss(learner, config.scale)
    return IdealInfoGain(n_worlds, config.observer, config.info_gain_hypotheses, config.scale, seed)
