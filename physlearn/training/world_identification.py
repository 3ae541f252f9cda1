"""A unit's world inferred online, and identification measured where it is still incomplete (issue 19, item 4).

With a setup-conditioned predictor (``model.relational.conditioned``, docs/conditioned.md), a unit of active
learning follows one world instance of its play (the first world of the first rollout stream of experience it hears
from) and feeds that world's frames, in order, to a :class:`~physlearn.inference.base.WorldInference`
(:func:`~physlearn.inference.factory.build_inference`, ``identification.inference``). After every ``observe`` the
inference sets the model's world (``set_world``), so the unit's predictor learns and predicts with the z inferred so
far, not with the true one it never sees. At ``identification.checkpoints`` frames of the followed world (30 ... 1,800:
a person's trial is 1,800 frames, and the ideal observer names the setup within about 120-240, so the early ones are
where identification is still incomplete) it measures:

* ``identification_regret``: the model's one-step weighted loss on a fixed sample of the unit's test windows with z as
  inferred minus with z true (the network as it is then; the generic error cancels);
* ``judgement_accuracy``: Bramley's questions read from the inference's answers against the true setup, ``force``
  (the share of the six pairs right) and ``mass`` (1 where the heavy puck, or none, is right);
* ``uncertainty``: the inference's own (posterior entropy in nats; the gradient fit's loss);
* with ``ideal_hypotheses``, the ideal observer's judgement accuracy on the same frames (perceptual noise calibrated
  to people), beside the learner's.

Once per unit it also measures ``headroom_world_specific``: the prior mixture's one-step loss minus the oracle's on
the unit's test windows (:func:`~physlearn.inference.measures.headroom_of_states`): what knowing this world
is worth to a perfect predictor, the most any method's identification can gain.

The record lives in the unit's curve (``curve["identification"]``), so it is checkpointed and resumed with it; a
resumed unit sets the model's world to the last z recorded and follows no new world (the inference's frames are not
checkpointed). The followed world is left when it restarts (its trial ended). An unconditioned predictor,
``identification.enabled: false``, or a method that plays other worlds than the unit's (the ``general`` arm: its
predictor stays at the prior mean, the world unknown) records nothing and changes nothing.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from physlearn.config import option
from physlearn.distributed.workers import Chunk
from physlearn.errors import InputError
from physlearn.inference.base import WorldInference
from physlearn.inference.config import InferenceConfig
from physlearn.inference.factory import build_inference
from physlearn.inference.measures import FRAME_CHECKPOINTS, TrialWindows, headroom_of_states, model_loss
from physlearn.methods import METHOD_SPECS
from physlearn.models.world_latent import setup_latent
from physlearn.observer.config import ObserverConfig
from physlearn.observer.play import hypothesis_sample
from physlearn.observer.posterior import Posterior
from physlearn.world.setups import WorldSetup

#: The curve's key for the record.
CURVE_KEY = "identification"
#: The per-checkpoint columns of the record, beside ``frames``.
COLUMNS = ("force_accuracy", "mass_accuracy", "identification_regret", "uncertainty")
#: The ideal observer's columns beside them, where ``ideal_hypotheses`` runs it.
IDEAL_COLUMNS = ("ideal_force_accuracy", "ideal_mass_accuracy")


@dataclass
class IdentificationConfig:
    """How a unit with a conditioned predictor infers its world and measures identification."""

    enabled: bool = option(
        True,
        "with a conditioned predictor: infer z online from one followed world's frames (the predictor then predicts "
        "with it) and measure identification; unconditioned predictors are never affected",
    )
    inference: InferenceConfig = option(
        InferenceConfig(), "the world inference (physlearn.inference; adapt world+network is not for units)"
    )
    checkpoints: list[int] = option(
        list(FRAME_CHECKPOINTS), "frames of the followed world at which identification is measured (ascending)"
    )
    regret_windows: int = option(1000, "test windows the identification regret is scored on", min=1, max=1_000_000)
    ideal_hypotheses: int = option(
        0,
        "the ideal observer scores the same frames beside the inference, over the true setup and this many others - 1 "
        "(a uniform sample; 3645: all); 0: not run",
        min=0,
        max=3645,
    )
    ideal: ObserverConfig = option(ObserverConfig(), "that ideal observer (perceptual noise calibrated to people)")
    headroom_windows: int = option(
        200,
        "test windows of the world-specific headroom (each replays all 3,645 setups one frame; 0: none)",
        min=0,
        max=100_000,
    )


def empty_record() -> dict[str, Any]:
    return {"frames": [], **{c: [] for c in COLUMNS + IDEAL_COLUMNS}, "z": None, "headroom": None}


class UnitIdentification:
    """The followed world's inference and its measures (see the module doc)."""

    def __init__(
        self,
        config: IdentificationConfig,
        model,
        weights: torch.Tensor,
        setup: WorldSetup,
        test_windows: tuple[np.ndarray, np.ndarray],
        record: dict[str, Any] | None = None,
        inference: WorldInference | None = None,
        headroom: dict[str, float] | None = None,
    ):
        """``test_windows``: the unit's test inputs (W, 5, 22) and targets (W, 16); ``record``: a resumed unit's
        (its curve's); ``inference``: one to use instead of the config's (tests hand in a fixed z); ``headroom``: the
        test windows' headroom measured before (it depends only on them and the setup)."""
        self.enabled = config.enabled and bool(getattr(model, "conditioned", False))
        self.config = config
        self.model = model
        self.weights = weights
        self.truth = setup
        self.resumed = record is not None
        self.record = record if record is not None else empty_record()
        self.following: tuple[int, int] | None = None
        self.done = not self.enabled or self.resumed
        if not self.enabled:
            return
        checkpoints = [int(c) for c in config.checkpoints]
        if not checkpoints or min(checkpoints) < 1 or sorted(set(checkpoints)) != checkpoints:
            raise InputError("identification.checkpoints", f"must be ascending positive frames, got {checkpoints}")
        self.checkpoints = checkpoints
        if self.resumed:
            if self.record.get("z") is not None:
                model.set_world(torch.tensor(self.record["z"], dtype=torch.float32))
            return
        if config.inference.adapt != "world":
            raise InputError("identification.inference.adapt", "must be world in a unit (the unit trains the network)")
        self.inference = inference if inference is not None else build_inference(config.inference, model, weights)
        self.inference.reset()
        self.ideal = (
            Posterior(config.ideal, hypothesis_sample(setup, config.ideal_hypotheses, config.ideal.seed))
            if config.ideal_hypotheses
            else None
        )
        inputs, targets = test_windows
        chosen = _first(len(inputs), config.regret_windows)
        self.sample = TrialWindows(torch.from_numpy(inputs[chosen].copy()), torch.from_numpy(targets[chosen].copy()))
        if headroom is not None:
            self.record["headroom"] = headroom
        elif config.headroom_windows:
            chosen = _first(len(inputs), config.headroom_windows)
            self.record["headroom"] = headroom_of_states(inputs[chosen, -1], targets[chosen], setup, weights)

    # -- following the world -------------------------------------------------------------

    def watch(self, chunk: Chunk) -> None:
        """Feed the followed world's frames of one chunk of experience (choosing the world on the first chunk)."""
        if self.done:
            return
        if self.following is None:
            self.following = chunk.stream
            if chunk.initial_obs is not None:
                self._feed(chunk.initial_obs[0])
        if chunk.stream != self.following:
            return
        for t in range(chunk.n_steps):
            if self.done:
                return
            if not chunk.transition[t, 0]:  # the world restarted: the followed trial is over
                self.done = True
                return
            self._feed(chunk.frames[t, 0])

    def observe_trial(self, frames: np.ndarray) -> None:
        """Follow one recorded trial (T, 22) of the world from its first frame (Figure 6.3's recordings)."""
        if not self.done:
            self._feed(frames)
            self.done = True

    def _feed(self, frames: np.ndarray) -> None:
        """Observe ``frames`` in pieces that end on the checkpoints, measuring at each."""
        last = self.checkpoints[-1]
        frames = frames[: max(0, last - self.inference.frames_seen)]
        while len(frames):
            seen = self.inference.frames_seen
            upcoming = next(c for c in self.checkpoints if c > seen)
            piece, frames = frames[: upcoming - seen], frames[upcoming - seen :]
            self.inference.observe(piece)
            if self.ideal is not None:
                self.ideal.observe(piece.astype(np.float64))
            self.model.set_world(torch.from_numpy(self.inference.z))  # any inference's z, the ideal observer's too
            if self.inference.frames_seen == upcoming:
                self._measure(upcoming)
        if self.inference.frames_seen >= last:
            self.done = True

    def _measure(self, frames: int) -> None:
        force, mass = self.inference.judgement().score(self.truth)
        z = self.inference.z
        device = next(self.model.parameters()).device
        sample = TrialWindows(self.sample.inputs.to(device), self.sample.targets.to(device))
        weights = self.weights.to(device)
        regret = model_loss(self.model, weights, sample, z) - model_loss(
            self.model, weights, sample, setup_latent(self.truth)
        )
        row = {
            "frames": frames,
            "force_accuracy": force,
            "mass_accuracy": float(mass),
            "identification_regret": regret,
            "uncertainty": float(self.inference.uncertainty()),
        }
        if self.ideal is not None:
            judged = self.ideal.judge(self.truth)
            row["ideal_force_accuracy"] = float(np.mean(judged.force_correct))
            row["ideal_mass_accuracy"] = float(judged.mass_correct)
        for key, value in row.items():
            self.record.setdefault(key, []).append(value)
        self.record["z"] = [float(v) for v in z]

    # -- what the unit reports ------------------------------------------------------------

    def summary(self) -> dict[str, Any]:
        """The unit summary's keys (none when disabled): per checkpoint reached, keyed by frames as text."""
        if not self.enabled:
            return {}
        return unit_summary(self.record)


def unit_summary(record: dict[str, Any]) -> dict[str, Any]:
    """A record's summary keys: ``identification_regret`` and ``judgement_accuracy`` (``force``, ``mass``) keyed by
    frames as text, ``headroom_world_specific`` (None where not measured) and the frames the z came from."""
    frames = [str(f) for f in record["frames"]]
    headroom = record.get("headroom")
    return {
        "identification_regret": dict(zip(frames, record["identification_regret"], strict=True)),
        "judgement_accuracy": {
            "force": dict(zip(frames, record["force_accuracy"], strict=True)),
            "mass": dict(zip(frames, record["mass_accuracy"], strict=True)),
        },
        "identification_uncertainty": dict(zip(frames, record["uncertainty"], strict=True)),
        **(
            {
                "ideal_judgement_accuracy": {
                    "force": dict(zip(frames, record["ideal_force_accuracy"], strict=True)),
                    "mass": dict(zip(frames, record["ideal_mass_accuracy"], strict=True)),
                }
            }
            if record.get("ideal_force_accuracy")
            else {}
        ),
        "headroom_world_specific": headroom["headroom"] if headroom else None,
        "identification_frames": int(record["frames"][-1]) if record["frames"] else 0,
    }


def _first(n: int, k: int) -> np.ndarray:
    """``k`` of ``n`` windows spread evenly over them (all where ``k >= n``), the same every run."""
    return np.unique(np.linspace(0, n - 1, num=min(n, k)).astype(np.int64))


def for_unit(config, predictor, test_samples, test_index: np.ndarray, curve: dict[str, Any]) -> UnitIdentification:
    """The identification of an active-learning unit (``config``: its :class:`ActiveConfig`; ``predictor``: its
    :class:`~physlearn.training.intrinsic.OnlinePredictor`), its record kept in (and resumed from) ``curve``."""
    model, settings = predictor.model, config.identification
    setup = WorldSetup.parse(config.setup, "setup")
    own_world = METHOD_SPECS[config.method].worlds == "own"  # the general arm plays other worlds: nothing to judge
    if not (settings.enabled and own_world and getattr(model, "conditioned", False)):
        off = dataclasses.replace(settings, enabled=False)
        return UnitIdentification(off, model, predictor.weights, setup, (np.zeros(0), np.zeros(0)))
    windows = test_samples.batch(test_index)
    tracker = UnitIdentification(settings, model, predictor.weights.cpu(), setup, windows, curve.get(CURVE_KEY))
    curve[CURVE_KEY] = tracker.record
    return tracker
