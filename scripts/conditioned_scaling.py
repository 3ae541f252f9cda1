"""The conditioned predictor against the oracle at several pre-training budgets (docs/conditioned.md, "Scaling").

For each checkpoint: the one-step weighted loss and the 30-frame open-loop rollout error on held-out trials with z
true, with z inferred by the learned observer from the trial's first 240 frames, and with z at the prior mean; the
oracle's (our simulator with the true setup) on the same windows; their ratios; and the budget (samples seen:
steps x batch size, from the checkpoint). The done-when margin (z true against the prior mean, the model as it
predicts) is split too: on the free-motion windows, and on the windows of held-out worlds (trials whose setup no
training trial of the checkpoint used). Writes JSON and a plot of the ratios against the budget with power-law
fits extrapolated to the targets (3x and 2x the oracle).

    python scripts/conditioned_scaling.py --data data/ctest --out docs/images/conditioned_scaling.png \
        --json runs/scaling.json runs/budget/*/checkpoints/latest.pt
"""

from __future__ import annotations

import argparse
import json

import numpy as np
import torch
from matplotlib.figure import Figure

from physlearn.data.shards import load_trials, read_manifest
from physlearn.data.windows import INPUT_FRAMES
from physlearn.evaluation.predictor_table import load_predictor
from physlearn.inference.learned_observer import LearnedObserver
from physlearn.models.lstm import weighted_loss
from physlearn.models.open_loop import open_loop, position_errors, rollout_windows
from physlearn.models.oracle import oracle_rollouts, trial_setups
from physlearn.models.relational import contact_gate
from physlearn.models.world_latent import prior_mean, setup_latents
from physlearn.world.layout import PUCKS
from physlearn.world.setups import WorldSetup

HORIZON = 30
TARGETS = {"loss_ratio": 3.0, "rollout_ratio": 2.0}
#: Table 6.1's "z inferred" row: the learned observer's z after this many of the trial's frames.
INFERENCE_FRAMES = 240


def measure(paths: list[str], data: str, starts: int, seed: int) -> dict:
    test = load_trials(data)
    latents = setup_latents(trial_setups(test))
    rng = np.random.default_rng(seed)
    trial = rng.integers(0, test.n_trials, starts)
    start = rng.integers(0, test.n_frames - INPUT_FRAMES - HORIZON, starts)
    window = rollout_windows(test.frames, trial, start, HORIZON)
    inputs = torch.from_numpy(window[:, :INPUT_FRAMES].copy())
    target = torch.from_numpy(window[:, INPUT_FRAMES][:, PUCKS].copy())
    oracle = oracle_rollouts(test, trial, start, HORIZON)  # (S, 30, 4, 4)
    free = (contact_gate(inputs) == 0).all(dim=1)[:, 0]  # every puck in free motion and unheld
    setups = trial_setups(test)
    weights = load_predictor(paths[0]).weights
    out = {
        "data": data,
        "windows": starts,
        "oracle": {
            "loss": float(weighted_loss(torch.from_numpy(oracle[:, 0].reshape(starts, -1)).float(), target, weights)),
            "rollout30": position_errors(torch.from_numpy(oracle), window, [HORIZON])[HORIZON],
        },
        "free_windows": int(free.sum()),
        "models": {},
    }
    for path in paths:
        predictor = load_predictor(path)
        model, meta = predictor.model, predictor.meta
        row = {"samples": int(meta["step"]) * int(meta["batch_size"]), "train_trials": meta["train_data"]["trials"]}
        held_out = torch.from_numpy(held_out_trials(setups, meta["train_data"]["dir"])[trial])
        row["held_out_windows"] = int(held_out.sum())
        inferred = torch.from_numpy(inferred_latents(model, predictor.weights, test.frames)[trial])
        worlds = (
            ("true", torch.from_numpy(latents[trial])),
            ("inferred240", inferred),
            ("prior", torch.from_numpy(prior_mean())),
        )
        for name, z in worlds:
            with torch.no_grad():
                pred = model(inputs, z)
            row[f"loss_{name}"] = float(weighted_loss(pred, target, weights))
            for part, mask in (("free", free), ("held_out", held_out)):
                row[f"loss_{name}_{part}"] = float(weighted_loss(pred[mask], target[mask], weights))
            rollout = open_loop(lambda x, z=z: model(x, z), window, HORIZON)
            row[f"rollout30_{name}"] = position_errors(rollout, window, [HORIZON])[HORIZON]
        row["loss_ratio"] = row["loss_true"] / out["oracle"]["loss"]
        for part in ("", "_free", "_held_out"):  # the share of the prior mean's loss that z true removes
            row[f"margin{part}"] = 1.0 - row[f"loss_true{part}"] / row[f"loss_prior{part}"]
        row["rollout_ratio"] = row["rollout30_true"] / out["oracle"]["rollout30"]
        out["models"][path] = row
    return out


def held_out_trials(setups: list[WorldSetup], train_dir: str) -> np.ndarray:
    """(trials,) bool: the trials whose setup no trial of the training set ``train_dir`` used."""
    trained = {WorldSetup.parse(s) for s in read_manifest(train_dir).get("setups", [])}
    return np.array([setup not in trained for setup in setups])


def inferred_latents(model, weights: torch.Tensor, frames: np.ndarray) -> np.ndarray:
    """Each trial's z (trials, 10) as the learned observer infers it from the trial's first
    :data:`INFERENCE_FRAMES` frames."""
    observer = LearnedObserver(model, weights)
    out = []
    for trial_frames in frames:
        observer.reset()
        observer.observe(trial_frames[:INFERENCE_FRAMES])
        out.append(observer.z)
    model.set_world(None)
    return np.stack(out)


def extrapolate(samples: np.ndarray, ratio: np.ndarray, target: float) -> tuple[float, float, float]:
    """The power law ``ratio = a samples^-b`` fitted in log-log: b, log a, and the samples where it reaches
    ``target``."""
    slope, intercept = np.polyfit(np.log(samples), np.log(ratio), 1)
    return -slope, intercept, float(np.exp((np.log(target) - intercept) / slope))


def plot(result: dict, path: str) -> dict:
    rows = sorted(result["models"].values(), key=lambda r: r["samples"])
    samples = np.array([r["samples"] for r in rows], dtype=float)
    fig = Figure(figsize=(6.5, 4), layout="constrained")
    ax = fig.subplots()
    fits = {}
    grid = np.logspace(np.log10(samples.min()), 10, 50)
    for key, label in (
        ("loss_ratio", "one-step loss / oracle's"),
        ("rollout_ratio", "30-frame rollout error / oracle's"),
    ):
        ratio = np.array([r[key] for r in rows])
        exponent, intercept, reach = extrapolate(samples, ratio, TARGETS[key])
        fits[key] = {"exponent": exponent, "samples_to_target": reach, "target": TARGETS[key]}
        (line,) = ax.plot(samples, ratio, marker="o", label=f"{label} (fit samples^-{exponent:.2f})")
        ax.plot(grid, np.exp(intercept) * grid**-exponent, color=line.get_color(), linestyle=":", lw=1)
        ax.axhline(TARGETS[key], color=line.get_color(), linestyle="--", lw=1)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("pre-training samples (windows seen)")
    ax.set_ylabel("ratio to the oracle, z true")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    ax.set_title("Conditioned predictor vs the oracle (dashed: targets; dotted: fits)", fontsize=9)
    fig.savefig(path, dpi=70)
    return fits


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoints", nargs="+")
    parser.add_argument("--data", required=True)
    parser.add_argument("--out", required=True, help="the plot (.png)")
    parser.add_argument("--json", required=True)
    parser.add_argument("--windows", type=int, default=4000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    torch.set_num_threads(1)
    result = measure(args.checkpoints, args.data, args.windows, args.seed)
    result["fits"] = plot(result, args.out)
    with open(args.json, "w") as f:
        json.dump(result, f, indent=1)
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
