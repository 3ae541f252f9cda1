"""Evaluating world predictors against the baselines: Table 6.1's test losses and open-loop rollouts.

*Test loss*: the weighted loss over test windows. A model is scored with the loss weights stored
in its checkpoint (those of its training set); the baselines with the first checkpoint's.

*Open-loop rollout*: from a window of 5 true frames, predict the next frame, append it (puck
values predicted; the cursor and held columns taken from the data, since the cursor is an input
the predictor does not model), predict again, and so on for 60 frames. The error after h frames
is the distance between predicted and true puck centres, averaged over pucks and rollouts, in
metres. Baselines roll out the same way: infinite inertia keeps the pucks where they were,
constant velocity moves them on with free damping, random takes a random other trial's pucks at
the same time.

*Oracle*: our own simulator with each trial's true setup, started from the window's last input
frame (:mod:`physlearn.models.oracle`), scored the same way in both: how far a model is from
the physics. It needs the set's manifest to list every trial's setup (``data generate`` writes it).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from physlearn.data.shards import TrialSet
from physlearn.data.windows import INPUT_FRAMES, WindowedSamples
from physlearn.evaluation.conditioned_rows import ROWS, is_conditioned, row_key, trial_latents
from physlearn.evaluation.statistics import mean_interval
from physlearn.models.baselines import (
    constant_velocity,
    constant_velocity_step,
    infinite_inertia,
    other_trials,
    random_frames,
)
from physlearn.models.factory import Predictor, model_from_checkpoint
from physlearn.models.lstm import weighted_loss
from physlearn.models.open_loop import open_loop, rollout_starts, rollout_windows, start_position_errors
from physlearn.models.oracle import oracle_rollouts, trial_setups
from physlearn.runs import load_checkpoint
from physlearn.world.layout import puck_view

HORIZONS = (1, 5, 30, 60)
BASELINE_LABELS = {
    "random": "Random baseline",
    "infinite_inertia": "Infinite inertia baseline",
    "constant_velocity": "Constant velocity baseline",
    "oracle": "Oracle (our simulator, true setup)",
}


@dataclass
class LoadedPredictor:
    path: str
    model: Predictor
    weights: torch.Tensor
    meta: dict

    @property
    def label(self) -> str:
        """The table row's name: the kind, and what sets it apart from the same kind's other rows."""
        config = self.model.config
        notes = []
        if config.kind == "relational" and config.relational.conditioned:
            notes.append("setup-conditioned")
        if config.kind == "relational" and config.relational.free_motion != "none":
            notes.append(f"free-motion rule: {config.relational.free_motion}")
        schedule = self.meta.get("config", {}).get("lr_schedule", "constant")
        if schedule != "constant":
            notes.append(f"{schedule} lr")
        return f"{config.kind.capitalize()} model" + (f" ({', '.join(notes)})" if notes else "")


def load_predictor(path: str | Path) -> LoadedPredictor:
    tensors, meta = load_checkpoint(path)
    model, weights = model_from_checkpoint(str(path), tensors, meta)
    model.eval()
    return LoadedPredictor(str(path), model, weights, meta)


def _model_fn(model: Predictor):
    def predict(inputs: torch.Tensor) -> torch.Tensor:
        with torch.no_grad():
            return model(inputs)

    return predict


def compute_test_losses(
    predictors: list[LoadedPredictor], trials: TrialSet, samples: int = 0, seed: int = 0, batch: int = 8192
) -> dict:
    """Loss of each model, baseline and (where the set lists its setups) the oracle on the same test windows."""
    windows = WindowedSamples(trials.frames)
    rng = np.random.default_rng(seed)
    index = np.sort(windows.epoch_order(rng, samples))
    base_weights = predictors[0].weights
    fns = {p.path: (_model_fn(p.model), p.weights) for p in predictors}
    fns["infinite_inertia"] = (infinite_inertia, base_weights)
    fns["constant_velocity"] = (constant_velocity, base_weights)
    setups = trial_setups(trials)
    # conditioned models: a row per z (true, inferred from 240 frames, prior mean), each trial's z on its windows
    latents = {p.path: trial_latents(p, trials, setups) for p in predictors if is_conditioned(p.model) and setups}
    rows = {row_key(path, row): (path, z) for path, by_row in latents.items() for row, z in by_row.items()}
    by_path = {p.path: p for p in predictors}
    totals = {key: 0.0 for key in list(fns) + list(rows) + ["random"] + (["oracle"] if setups else [])}
    random_rng = np.random.default_rng(seed + 1)
    for k in range(0, len(index), batch):
        part = index[k : k + batch]
        x, y = windows.batch(part)
        x_t, y_t = torch.from_numpy(x), torch.from_numpy(y)
        for key, (fn, w) in fns.items():
            totals[key] += float(weighted_loss(fn(x_t), y_t, w, reduce=False).sum())
        trial, start = windows.locate(part)
        for key, (path, z) in rows.items():
            with torch.no_grad():
                pred = by_path[path].model(x_t, torch.from_numpy(z[trial]))
            totals[key] += float(weighted_loss(pred, y_t, by_path[path].weights, reduce=False).sum())
        guess = torch.from_numpy(random_frames(trials.frames, trial, start + INPUT_FRAMES, random_rng))
        totals["random"] += float(weighted_loss(guess, y_t, base_weights, reduce=False).sum())
        if setups:
            oracle = torch.from_numpy(
                oracle_rollouts(trials, trial, start, 1, setups)[:, 0].reshape(len(part), -1)
            ).float()
            totals["oracle"] += float(weighted_loss(oracle, y_t, base_weights, reduce=False).sum())
    return {key: value / len(index) for key, value in totals.items()}


@dataclass
class RolloutErrors:
    """Open-loop rollout errors of every model and baseline from the same starts.

    ``per_start[key]`` (S, len(horizons)): each start's mean puck position error (m) per horizon, ``key`` a
    checkpoint path or a baseline's name; ``trials`` (S,): the test trial each start lies in, the unit of the
    intervals (starts within one trial share its world and its play).
    """

    per_start: dict[str, np.ndarray]
    trials: np.ndarray
    horizons: tuple[int, ...]

    @property
    def n_trials(self) -> int:
        """How many test trials the starts lie in."""
        return len(np.unique(self.trials))

    @property
    def means(self) -> dict[str, dict[int, float]]:
        """Mean error (m) per key and horizon."""
        return {
            key: {h: float(e) for h, e in zip(self.horizons, errors.mean(axis=0), strict=True)}
            for key, errors in self.per_start.items()
        }

    def minus(self, baseline: str, keys: list[str]) -> dict[str, dict[int, dict]]:
        """Per key and horizon, its error minus ``baseline``'s from the same starts (m): the mean over starts and
        a 95% t-interval over the test trials (each trial's starts averaged first)."""
        trial_ids, per_trial = np.unique(self.trials, return_inverse=True)
        counts = np.bincount(per_trial, minlength=len(trial_ids))
        out = {}
        for key in keys:
            difference = self.per_start[key] - self.per_start[baseline]  # (S, H)
            trial_means = np.stack(
                [np.bincount(per_trial, weights=difference[:, k]) / counts for k in range(len(self.horizons))],
                axis=1,
            )
            out[key] = {}
            for k, h in enumerate(self.horizons):
                stats = mean_interval(trial_means[:, k])
                stats["mean"] = float(difference[:, k].mean())  # the table's own difference, start-weighted
                out[key][h] = stats
        return out


def rollout_errors(
    predictors: list[LoadedPredictor], trials: TrialSet, starts: int = 512, horizons=HORIZONS, seed: int = 0
) -> RolloutErrors:
    """Open-loop rollout errors per start, for every model, baseline and the oracle, from the same ``starts``."""
    frames = trials.frames
    n, t_len, _ = frames.shape
    longest = max(horizons)
    trial, start = rollout_starts(n, t_len, starts, longest, seed)
    window = rollout_windows(frames, trial, start, longest)  # (S, 5 + H, 22)
    per_start: dict[str, np.ndarray] = {}

    def record(key: str, predicted: torch.Tensor) -> None:
        per_start[key] = start_position_errors(predicted, window, horizons)

    for p in predictors:
        record(p.path, open_loop(_model_fn(p.model), window, longest))
    base = torch.from_numpy(window.copy())
    last = puck_view(base[:, INPUT_FRAMES - 1])  # (S, 4, 4)
    record("infinite_inertia", last[:, None].expand(-1, longest, -1, -1))
    states, state = [], last
    for _ in range(longest):
        state = constant_velocity_step(state)
        states.append(state)
    record("constant_velocity", torch.stack(states, dim=1))
    other = other_trials(trial, n, np.random.default_rng(seed + 1))
    guess = frames[other[:, None], start[:, None] + INPUT_FRAMES + np.arange(longest)]
    record("random", torch.from_numpy(puck_view(guess).copy()))
    setups = trial_setups(trials)
    if setups:
        record("oracle", torch.from_numpy(oracle_rollouts(trials, trial, start, longest, setups)).float())
    return RolloutErrors(per_start, np.asarray(trial), tuple(horizons))


def _fmt(value: float) -> str:
    return f"{value:.4f}"


def _label_order(label: str) -> tuple[str, int]:
    """A row's place: by model label, a conditioned model's rows by z after it in :data:`ROWS`' order."""
    for k, row in enumerate(ROWS, 1):
        if label.endswith(f", {row}"):
            return label[: -len(row) - 2], k
    return label, 0


def table_6_1(predictors: list[LoadedPredictor], losses: dict) -> list[str]:
    """Markdown lines: rows model x learning rate, columns epochs; then the baselines."""
    epochs = sorted({int(p.meta.get("epoch", 0)) for p in predictors})
    groups: dict[tuple[str, float], dict[int, float]] = {}
    for p in predictors:
        lr, epoch = float(p.meta.get("lr", float("nan"))), int(p.meta.get("epoch", 0))
        groups.setdefault((p.label, lr), {})[epoch] = losses[p.path]
        for row in ROWS:  # a conditioned model's rows by z (conditioned_rows)
            if row_key(p.path, row) in losses:
                groups.setdefault((f"{p.label}, {row}", lr), {})[epoch] = losses[row_key(p.path, row)]
    header = "| Model & baseline | Learning rate | " + " | ".join(f"{e} epochs" for e in epochs) + " |"
    lines = [header, "|" + " --- |" * (2 + len(epochs))]
    for (label, lr), by_epoch in sorted(groups.items(), key=lambda kv: (*_label_order(kv[0][0]), -kv[0][1])):
        cells = [_fmt(by_epoch[e]) if e in by_epoch else "" for e in epochs]
        lines.append(f"| {label} | {lr:g} | " + " | ".join(cells) + " |")
    for key, label in BASELINE_LABELS.items():
        if key in losses:
            lines.append(f"| {label} | | {_fmt(losses[key])} |" + " |" * (len(epochs) - 1))
    return lines


def _horizon_header(first: str, horizons) -> list[str]:
    """A rollout table's header and rule: ``first``, learning rate, epochs, one column per horizon."""
    columns = " | ".join(f"{h} frame{'s' if h > 1 else ''}" for h in horizons)
    return [f"| {first} | Learning rate | Epochs | {columns} |", "|" + " --- |" * (3 + len(horizons))]


def _model_row(p: LoadedPredictor, cells: list[str]) -> str:
    """A rollout table's row for model ``p``: its label, learning rate and epoch, then ``cells``."""
    return f"| {p.label} | {p.meta.get('lr', float('nan')):g} | {p.meta.get('epoch', '')} | " + " | ".join(cells) + " |"


def difference_table(predictors: list[LoadedPredictor], differences: dict, horizons=HORIZONS) -> list[str]:
    """Rows of each model's rollout error minus constant velocity's, in mm, with the 95% interval over trials."""

    def cell(stats: dict) -> str:
        low, high = (1000 * bound for bound in stats["ci"]) if stats["ci"] else (float("nan"),) * 2
        return f"{1000 * stats['mean']:+.2f} [{low:+.2f}, {high:+.2f}]"

    rows = [_model_row(p, [cell(differences[p.path][h]) for h in horizons]) for p in predictors]
    return _horizon_header("Model", horizons) + rows


def rollout_table(predictors: list[LoadedPredictor], errors: dict, horizons=HORIZONS) -> list[str]:
    lines = _horizon_header("Model & baseline", horizons)
    for p in predictors:
        lines.append(_model_row(p, [f"{errors[p.path][h]:.4f}" for h in horizons]))
    for key, label in BASELINE_LABELS.items():
        if key in errors:
            lines.append(f"| {label} | | | " + " | ".join(f"{errors[key][h]:.4f}" for h in horizons) + " |")
    return lines
