"""Identification where it is still incomplete: regret and judgement accuracy against the frames of a world seen.

For each held-out trial (a world: the test set's manifest lists its setup) every inference method
(:mod:`physlearn.inference`) is fed the trial's frames in order and read at :data:`FRAME_CHECKPOINTS`:

* **identification regret**: the conditioned model's one-step weighted loss with z as inferred minus with z true,
  on a fixed sample of the trial's windows (the generic error, common to both, cancels);
* **judgement accuracy** read from the method's answers (:class:`~physlearn.inference.base.WorldJudgement`): the
  share of the six pair questions (attract / none / repel) and whether the heavy puck (or none) is right;
* its ``uncertainty()`` (the posteriors' entropy in nats; the gradient fit's loss).

The ideal observer (simulator likelihood, perceptual noise calibrated to people) is one of the methods, and people's
accuracies (Bramley et al. 2018, experiment 1: :func:`physlearn.observer.strategies.people`) are the reference lines.
Each trial also gets the **world-specific headroom**: on the same windows, the loss of the prior mixture (our
simulator run one step under every one of the 3,645 setups, the predictions averaged under the uniform prior) minus
the oracle's (the true setup's run in the same replay): what knowing the world is worth to a perfect predictor.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch
from matplotlib.figure import Figure
from matplotlib.ticker import NullFormatter

from physlearn.data.shards import TrialSet
from physlearn.inference.base import WorldInference
from physlearn.inference.measures import FRAME_CHECKPOINTS, TrialWindows, headroom, model_loss
from physlearn.models.factory import Predictor
from physlearn.models.oracle import trial_setups
from physlearn.models.world_latent import setup_latent
from physlearn.observer.strategies import people
from physlearn.world.setups import WorldSetup

#: People's conditions drawn as reference lines.
PEOPLE_CONDITIONS = ("passive", "active", "yoked")


def identify_trial(
    frames: np.ndarray,
    setup: WorldSetup,
    methods: Mapping[str, WorldInference],
    model: Predictor,
    weights: torch.Tensor,
    checkpoints: Sequence[int] = FRAME_CHECKPOINTS,
    windows: int = 1000,
    seed: int = 0,
) -> dict[str, Any]:
    """One trial's measures per method at each checkpoint (those within the trial), and the model's loss with z true
    and at the prior mean on the same windows."""
    sample = TrialWindows.sample(frames, windows, seed)
    true_loss = model_loss(model, weights, sample, setup_latent(setup))
    out: dict[str, Any] = {"setup": setup.to_list(), "loss_z_true": true_loss, "methods": {}}
    reached = [f for f in checkpoints if f <= len(frames)]
    for name, inference in methods.items():
        inference.reset()
        rows, seen = {}, 0
        for frame in reached:
            inference.observe(frames[seen:frame])
            seen = frame
            force, mass = inference.judgement().score(setup)
            loss = model_loss(model, weights, sample, inference.z)
            rows[str(frame)] = {
                "force_accuracy": force,
                "mass_accuracy": float(mass),
                "identification_regret": loss - true_loss,
                "uncertainty": inference.uncertainty(),
            }
        out["methods"][name] = rows
    return out


MEASURES = ("force_accuracy", "mass_accuracy", "identification_regret")
#: The summaries by play: a trial's ``interactive`` flag (the random interactor) or not (passive).
PLAYS = {"passive": False, "random": True}


def summarise(trials: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Per method, per measure, per checkpoint: the mean over trials and the trials it is over."""
    summary: dict[str, Any] = {}
    for name in trials[0]["methods"]:
        per_method = {}
        for measure in MEASURES:
            per_frames = {}
            for frame in trials[0]["methods"][name]:
                values = [t["methods"][name][frame][measure] for t in trials if frame in t["methods"][name]]
                per_frames[frame] = {"mean": float(np.mean(values)), "trials": len(values)}
            per_method[measure] = per_frames
        summary[name] = per_method
    return summary


def identify(
    trials: TrialSet,
    methods: Mapping[str, WorldInference],
    model: Predictor,
    weights: torch.Tensor,
    n_trials: int,
    checkpoints: Sequence[int] = FRAME_CHECKPOINTS,
    windows: int = 1000,
    headroom_windows: int = 200,
    seed: int = 0,
    on_trial: Callable[[int], None] | None = None,
) -> dict[str, Any]:
    """The measures on the first ``n_trials`` trials of a set whose manifest lists their setups."""
    setups = trial_setups(trials)
    if setups is None:
        raise ValueError(f"{trials.directory}: the manifest lists no per-trial setups")
    results = []
    for k in range(min(n_trials, trials.n_trials)):
        record = identify_trial(trials.frames[k], setups[k], methods, model, weights, checkpoints, windows, seed)
        record["trial"] = k
        record["interactive"] = bool(trials.interactive[k])
        if headroom_windows:
            record["headroom"] = headroom(trials.frames[k], setups[k], headroom_windows, weights, seed)
        results.append(record)
        if on_trial is not None:
            on_trial(k)
    out = {
        "trials": results,
        "summary": summarise(results),
        "by_play": {
            play: summarise(chosen)
            for play, flag in PLAYS.items()
            if (chosen := [r for r in results if r["interactive"] == flag])
        },
        "people": people()["judgement_accuracy_experiment_1"],
    }
    if headroom_windows:
        out["headroom_world_specific"] = float(np.mean([r["headroom"]["headroom"] for r in results]))
        out["loss_z_true"] = float(np.mean([r["loss_z_true"] for r in results]))
    return out


def plot_judgements(result: Mapping[str, Any], path: str | Path) -> Path:
    """Force and mass accuracy against frames per method (mean over trials), people's conditions as lines."""
    curves = {
        name: {
            question: {f: v["mean"] for f, v in per_method[measure].items()}
            for question, measure in (("force", "force_accuracy"), ("mass", "mass_accuracy"))
        }
        for name, per_method in result["summary"].items()
    }
    title = f"Judgement accuracy read from z, mean over {len(result['trials'])} held-out trials"
    return plot_accuracy(curves, result["people"], path, title)


def plot_accuracy(
    curves: Mapping[str, Mapping[str, Mapping[str, float]]],
    reference: Mapping[str, Any],
    path: str | Path,
    title: str,
    dashed: Sequence[str] = (),
) -> Path:
    """Force and mass accuracy against frames seen: ``curves[name]["force" | "mass"][frames as text]``, with people's
    conditions from ``reference`` (``people()["judgement_accuracy_experiment_1"]``) as lines; the curves named in
    ``dashed`` are drawn dashed (the ideal observer beside a learner)."""
    fig = Figure(figsize=(10, 4), layout="constrained")
    axes = fig.subplots(1, 2)
    styles = dict(zip(PEOPLE_CONDITIONS, ("--", ":", "-."), strict=True))
    for ax, question in zip(axes, ("force", "mass"), strict=True):
        ticks: set[int] = set()
        for name, by_question in curves.items():
            frames = sorted(by_question[question], key=int)
            style = "--" if name in dashed else "-"
            ax.plot([int(f) for f in frames], [by_question[question][f] for f in frames], style, marker="o", label=name)
            ticks.update(int(f) for f in frames)
        for condition in PEOPLE_CONDITIONS:
            ax.axhline(
                reference[question][condition],
                color="black",
                linestyle=styles[condition],
                lw=1,
                label=f"people, {condition} (1,800 frames)",
            )
        ax.set_xscale("log")
        ax.set_xticks(sorted(ticks), [str(t) for t in sorted(ticks)])
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel("frames of the world seen")
        ax.set_ylabel(f"{question} judgements right (share)")
        ax.set_ylim(0, 1.02)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle(title)
    path = Path(path)
    fig.savefig(path, dpi=80)
    return path
