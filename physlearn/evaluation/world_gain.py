"""World-specific learning: how much of a predictor's remaining loss its own world's data removes.

A pre-trained predictor is continued, the dissertation's way of adapting it (one pass, Adam, as in
active learning), on ``F`` fresh frames of one held-out world, and, as the control, on ``F`` frames
of other random worlds (the general control: the same amount and kind of data, half of it with the
random interactor, only the world differs). Both are scored on a test set of the held-out world.
What the world's own data adds beyond more data of the same kind is

    share = (loss after the general frames - loss after the world's frames) / loss after the general frames,

the fraction of the loss left after general learning that the world's hidden part (its pair
forces and heavy puck) accounts for and the model learned. It is computed per (world, seed) and
summarised with a 95% Student t-interval over them. A larger share means a model whose loss on a
world responds to that world's data, which is what the active-learning comparison measures.

The held-out worlds are random setups with forces that no trial of the pre-training set used.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from physlearn.config import option
from physlearn.data.generate import DataConfig, generate
from physlearn.data.shards import MANIFEST, TrialSet, load_trials
from physlearn.data.windows import WindowedSamples
from physlearn.errors import InputError
from physlearn.evaluation.predictor_table import load_predictor
from physlearn.evaluation.statistics import mean_interval
from physlearn.models.lstm import weighted_loss
from physlearn.training.intrinsic import OnlinePredictor
from physlearn.world.constants import TRIAL_FRAMES
from physlearn.world.setups import WorldSetup, all_setups


@dataclass
class WorldGainConfig:
    """The world-specific learning experiment."""

    out: str = option("runs/world_gain", "output directory (data sets, results.json, table.md)")
    label: str = option(
        "", "suffix of the result files (results_LABEL.json, table_LABEL.md), so runs can share the data sets"
    )
    checkpoints: list[str] = option([], "pre-trained predictors to continue (any kinds; e.g. Table 6.1's)")
    pretrain_data: str = option("", "the predictors' training set: its setups are never held out ('' = none excluded)")
    worlds: int = option(5, "held-out worlds (random setups with forces)", min=1)
    world_seed: int = option(7, "seed choosing the held-out worlds")
    seeds: int = option(2, "seeds per world (fresh data and training order)", min=1)
    frames: list[int] = option([100_000], "amounts of fresh frames to continue on (each a separate continuation)")
    test_trials: int = option(10, "test trials per held-out world (half interactive)", min=1)
    test_samples: int = option(10_000, "test windows scored per world (a fixed random sample; 0: all)", min=0)
    interactive_fraction: float = option(0.5, "fraction of fresh trials with the random interactor", min=0.0, max=1.0)
    lr: float = option(3e-4, "Adam learning rate of the continuation (the comparison's active.predictor.lr)", min=0.0)
    batch_size: int = option(256, "minibatch of the continuation (the comparison's active.predictor.batch_size)", min=1)
    threads: int = option(1, "torch threads", min=1)


def held_out_worlds(n: int, seed: int, excluded: set[WorldSetup]) -> list[WorldSetup]:
    """``n`` random setups with forces, none of them in ``excluded``."""
    candidates = [s for s in all_setups() if s.has_forces and s not in excluded]
    rng = np.random.default_rng(seed)
    return [candidates[k] for k in rng.permutation(len(candidates))[:n]]


def _data(
    out: Path,
    name: str,
    trials: int,
    seed: int,
    interactive: float,
    setup: WorldSetup | None,
    excluded: list[WorldSetup],
) -> TrialSet:
    """A trial set made once under ``out/name`` (serially in this process) and loaded."""
    directory = out / name
    if not (directory / MANIFEST).exists():
        config = DataConfig(
            name=name,
            trials=trials,
            interactive_fraction=interactive,
            no_force_fraction=0.0,
            setup=setup.to_list() if setup else [],
            exclude_setups=[s.to_list() for s in excluded],
            seed=seed,
            trials_per_shard=max(1, min(trials, 50)),
            workers=0,
        )
        generate(config, directory, progress=False)
    return load_trials(directory)


def _windows(trials: TrialSet, count: int) -> tuple[np.ndarray, np.ndarray]:
    """The first ``count`` windows of a set, in trial order (every fresh frame one sample)."""
    samples = WindowedSamples(trials.frames)
    if count > len(samples):
        raise InputError("frames", f"{count} fresh frames asked, the set holds {len(samples)} windows")
    return samples.batch(np.arange(count))


def _test_loss(
    model: torch.nn.Module, weights: torch.Tensor, test: tuple[np.ndarray, np.ndarray], batch: int = 8192
) -> float:
    x, y = test
    total = 0.0
    model.eval()
    with torch.no_grad():
        for k in range(0, len(x), batch):
            total += float(
                weighted_loss(
                    model(torch.from_numpy(x[k : k + batch])), torch.from_numpy(y[k : k + batch]), weights, reduce=False
                ).sum()
            )
    return total / len(x)


def _continued(
    checkpoint: str, data: tuple[np.ndarray, np.ndarray], config: WorldGainConfig, seed: int
) -> tuple[torch.nn.Module, torch.Tensor]:
    """The checkpoint's model after one pass of online training over ``data``."""
    loaded = load_predictor(checkpoint)
    torch.manual_seed(seed)
    online = OnlinePredictor(loaded.model.train(), loaded.weights, config.lr, config.batch_size, seed=seed)
    online.train(*data, measure=False)
    return online.model.eval(), loaded.weights


def run_world_gain(config: WorldGainConfig) -> dict[str, Any]:
    """Run every (checkpoint, frames, seed, world) continuation; returns and writes the results."""
    if not config.checkpoints:
        raise InputError("checkpoints", "name at least one pre-trained predictor")
    torch.set_num_threads(config.threads)
    out = Path(config.out)
    out.mkdir(parents=True, exist_ok=True)
    excluded = (
        {WorldSetup.parse(s) for s in load_trials(config.pretrain_data).manifest.get("setups", [])}
        if config.pretrain_data
        else set()
    )
    worlds = held_out_worlds(config.worlds, config.world_seed, excluded)
    trials_needed = math.ceil(max(config.frames) / (TRIAL_FRAMES - 5)) + 1
    rng = np.random.default_rng(config.world_seed)
    tests = []
    for w, world in enumerate(worlds):
        test = _data(out, f"test_world{w}", config.test_trials, 1000 + w, 0.5, world, [])
        samples = WindowedSamples(test.frames)
        tests.append(samples.batch(np.sort(samples.epoch_order(rng, config.test_samples))))
    rows = []
    for seed in range(config.seeds):
        general = _data(
            out, f"general_seed{seed}", trials_needed, 2000 + seed, config.interactive_fraction, None, worlds
        )
        own = [
            _data(
                out,
                f"world{w}_seed{seed}",
                trials_needed,
                3000 + 100 * seed + w,
                config.interactive_fraction,
                world,
                [],
            )
            for w, world in enumerate(worlds)
        ]
        for checkpoint in config.checkpoints:
            start = load_predictor(checkpoint)
            before = [_test_loss(start.model, start.weights, test) for test in tests]
            for frames in config.frames:
                model, weights = _continued(checkpoint, _windows(general, frames), config, seed)
                after_general = [_test_loss(model, weights, test) for test in tests]
                for w, world in enumerate(worlds):
                    model, weights = _continued(checkpoint, _windows(own[w], frames), config, seed)
                    after_own = _test_loss(model, weights, tests[w])
                    rows.append(
                        {
                            "checkpoint": checkpoint,
                            "kind": start.model.config.kind,
                            "frames": frames,
                            "seed": seed,
                            "world": world.to_list(),
                            "loss_before": before[w],
                            "loss_general": after_general[w],
                            "loss_own": after_own,
                            "share": (after_general[w] - after_own) / after_general[w],
                        }
                    )
                    print(json.dumps(rows[-1]), flush=True)
    result = {"worlds": [w.to_list() for w in worlds], "rows": rows, "summary": summarise(rows)}
    suffix = f"_{config.label}" if config.label else ""
    (out / f"results{suffix}.json").write_text(json.dumps(result, indent=1) + "\n")
    (out / f"table{suffix}.md").write_text("\n".join(table(result["summary"])) + "\n")
    return result


def summarise(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per (checkpoint, frames): the mean losses and the share's mean with its 95% interval over worlds.

    The world is the unit of independence, as in the comparison: each world's seeds are averaged first. The
    (world, seed) units are not independent: one seed's general continuation is every world's control in it.
    """
    groups: dict[tuple[str, int], list[dict[str, Any]]] = {}
    for row in rows:
        groups.setdefault((row["checkpoint"], row["frames"]), []).append(row)
    summary = []
    for (checkpoint, frames), group in groups.items():
        entry = {
            "checkpoint": checkpoint,
            "kind": group[0]["kind"],
            "frames": frames,
            "units": len(group),
            "worlds": len({str(r["world"]) for r in group}),
        }
        for key in ("loss_before", "loss_general", "loss_own"):
            entry[key] = float(np.mean([r[key] for r in group]))
        by_world: dict[str, list[float]] = {}
        for r in group:
            by_world.setdefault(json.dumps(r["world"]), []).append(r["share"])
        world_shares = [float(np.mean(shares)) for shares in by_world.values()]
        entry["share"] = mean_interval(world_shares)
        entry["worlds_positive"] = sum(share > 0 for share in world_shares)
        summary.append(entry)
    return summary


def table(summary: list[dict[str, Any]]) -> list[str]:
    lines = [
        "| Model | Checkpoint | Fresh frames | Units (worlds x seeds) | Loss before | After general frames | After the "
        "world's frames | World-specific share of the remaining loss (95% interval over worlds) | Worlds above 0 |",
        "|" + " --- |" * 9,
    ]
    for e in summary:
        share = e["share"]
        interval = f"[{share['ci'][0]:.3f}, {share['ci'][1]:.3f}]" if share["ci"] else "n < 2"
        lines.append(
            f"| {e['kind']} | {e['checkpoint']} | {e['frames']:,} | {e['units']} ({e['worlds']} worlds) | "
            f"{e['loss_before']:.5f} | {e['loss_general']:.5f} | {e['loss_own']:.5f} | "
            f"{share['mean']:.3f} {interval} | {e['worlds_positive']}/{e['worlds']} |"
        )
    return lines
