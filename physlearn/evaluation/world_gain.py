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

import hashlib
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from physlearn.config import config_to_dict, option
from physlearn.data.generate import DataConfig, generate
from physlearn.data.shards import MANIFEST, TrialSet, load_trials
from physlearn.data.windows import WindowedSamples
from physlearn.errors import InputError
from physlearn.evaluation.predictor_table import LoadedPredictor, load_predictor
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
    threads: int = option(1, "torch threads (each continuation's)", min=1)
    parallel: int = option(
        2, "continuations (and data shards) run as this many Ray tasks at once on this machine (1: serial)", min=1
    )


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
    workers: int = 0,
) -> Path:
    """The directory of a trial set made once under ``out/name`` (``workers`` Ray tasks; 0: in this process).

    The set's bytes do not depend on ``workers`` (physlearn.data.generate).
    """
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
            workers=workers,
        )
        generate(config, directory, progress=False)
    return directory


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


@dataclass(frozen=True)
class Continuation:
    """One one-pass continuation, and the test sets its result is scored on.

    ``checkpoints`` train alike (:func:`training_groups`): the first is continued and every one of them is scored
    with the continued weights, each under its own config (a ``predict`` checkpoint with its rule).
    """

    checkpoints: tuple[str, ...]
    #: The trial set whose first ``frames`` windows are the fresh frames.
    data: str
    frames: int
    seed: int
    #: The held-out world whose own frames these are; None for the general control.
    world: int | None
    #: (world index, test inputs, test targets) to score on.
    tests: tuple[tuple[int, np.ndarray, np.ndarray], ...]
    lr: float
    batch_size: int
    threads: int


def continue_and_score(task: Continuation) -> dict[str, Any]:
    """Run one continuation (in this process or a Ray task); returns each checkpoint's loss on each test world.

    A module-level function of its argument alone, so the serial and the parallel runs compute the same numbers.
    """
    torch.set_num_threads(task.threads)
    data = _windows(load_trials(task.data), task.frames)
    loaded = load_predictor(task.checkpoints[0])
    torch.manual_seed(task.seed)
    online = OnlinePredictor(loaded.model.train(), loaded.weights, task.lr, task.batch_size, seed=task.seed)
    online.train(*data, measure=False)
    state = online.model.state_dict()
    losses = {}
    for path in task.checkpoints:
        scored = load_predictor(path)
        scored.model.load_state_dict(state)
        losses[path] = {w: _test_loss(scored.model.eval(), scored.weights, (x, y)) for w, x, y in task.tests}
    return {"key": (task.checkpoints, task.frames, task.seed, task.world), "losses": losses}


def training_identity(loaded: LoadedPredictor) -> str:
    """What a continuation of ``loaded`` depends on: its weights, loss weights and how its model trains.

    The free-motion rule ``predict`` acts in eval mode only (``RelationalPredictor.uses_free_motion``), so a
    ``predict`` model trains exactly as the same weights without the rule; only its scoring differs.
    """
    config = config_to_dict(loaded.model.config)
    if config.get("relational", {}).get("free_motion") == "predict":
        config["relational"]["free_motion"] = "none"
    digest = hashlib.sha256(json.dumps(config, sort_keys=True).encode())
    for name, tensor in sorted(loaded.model.state_dict().items()):
        digest.update(name.encode())
        digest.update(tensor.detach().cpu().contiguous().numpy().tobytes())
    digest.update(loaded.weights.detach().cpu().float().numpy().tobytes())
    return digest.hexdigest()


def training_groups(loaded: list[LoadedPredictor]) -> list[tuple[str, ...]]:
    """The checkpoints grouped by :func:`training_identity`, in their given order: one continuation a group.

    Table 6.1's relational ``predict`` checkpoint is the ``none`` one's weights (the same training), so its rows
    reuse the ``none`` rows' continuations and only score them with the rule.
    """
    groups: dict[str, list[str]] = {}
    for predictor in loaded:
        groups.setdefault(training_identity(predictor), []).append(predictor.path)
    return [tuple(paths) for paths in groups.values()]


def _progress(done: int, total: int, result: dict[str, Any], labels: dict[str, str], worlds: list[WorldSetup]) -> str:
    """One line a finished continuation: which, and its test loss (the mean over the worlds for the control)."""
    _, frames, seed, world = result["key"]
    where = "general control" if world is None else f"world {world} {worlds[world].to_list()}"
    losses = ", ".join(
        f"{labels[path]} {float(np.mean(list(by_world.values()))):.5f}" for path, by_world in result["losses"].items()
    )
    return f"world_gain: [{done}/{total}] seed {seed}, {where}, {frames:,} frames: loss {losses}"


def run_world_gain(config: WorldGainConfig) -> dict[str, Any]:
    """Run every (checkpoint, frames, seed, world) continuation; returns and writes the results.

    The checkpoints are read first (a bad one stops the run before any data is made). The data sets are made
    once, in order; the continuations are independent and run ``parallel`` at a time (Ray tasks of a local
    runtime, one torch thread each; 1: one by one here), each printing a line when it ends.
    """
    if not config.checkpoints:
        raise InputError("checkpoints", "name at least one pre-trained predictor")
    torch.set_num_threads(config.threads)
    loaded = [load_predictor(path) for path in config.checkpoints]
    out = Path(config.out)
    out.mkdir(parents=True, exist_ok=True)
    excluded = (
        {WorldSetup.parse(s) for s in load_trials(config.pretrain_data).manifest.get("setups", [])}
        if config.pretrain_data
        else set()
    )
    worlds = held_out_worlds(config.worlds, config.world_seed, excluded)
    trials_needed = math.ceil(max(config.frames) / (TRIAL_FRAMES - 5)) + 1
    workers = config.parallel if config.parallel > 1 else 0
    rng = np.random.default_rng(config.world_seed)
    tests = []
    for w, world in enumerate(worlds):
        test = load_trials(_data(out, f"test_world{w}", config.test_trials, 1000 + w, 0.5, world, [], workers))
        samples = WindowedSamples(test.frames)
        tests.append(samples.batch(np.sort(samples.epoch_order(rng, config.test_samples))))
    before = {p.path: [_test_loss(p.model, p.weights, test) for test in tests] for p in loaded}
    groups = training_groups(loaded)
    tasks = []
    for seed in range(config.seeds):
        fresh: dict[int | None, Path] = {
            None: _data(
                out,
                f"general_seed{seed}",
                trials_needed,
                2000 + seed,
                config.interactive_fraction,
                None,
                worlds,
                workers,
            )
        }
        for w, world in enumerate(worlds):
            name, data_seed = f"world{w}_seed{seed}", 3000 + 100 * seed + w
            fresh[w] = _data(out, name, trials_needed, data_seed, config.interactive_fraction, world, [], workers)
        for group in groups:
            for frames in config.frames:
                for w, directory in fresh.items():
                    scored = range(len(worlds)) if w is None else [w]
                    tests_of = tuple((v, *tests[v]) for v in scored)
                    tasks.append(
                        Continuation(
                            group,
                            str(directory),
                            frames,
                            seed,
                            w,
                            tests_of,
                            config.lr,
                            config.batch_size,
                            config.threads,
                        )
                    )
    labels = {p.path: p.label for p in loaded}
    finished: dict[tuple[tuple[str, ...], int, int, int | None], dict[str, dict[int, float]]] = {}
    from physlearn.ray_session import map_tasks  # imports Ray, which a serial run does not need at import time

    for result in map_tasks(continue_and_score, tasks, config.parallel):
        finished[result["key"]] = result["losses"]
        print(_progress(len(finished), len(tasks), result, labels, worlds), flush=True)
    group_of = {path: group for group in groups for path in group}
    rows = []
    for seed in range(config.seeds):
        for predictor in loaded:
            group = group_of[predictor.path]
            for frames in config.frames:
                general = finished[(group, frames, seed, None)][predictor.path]
                for w, world in enumerate(worlds):
                    own = finished[(group, frames, seed, w)][predictor.path][w]
                    rows.append(
                        {
                            "checkpoint": predictor.path,
                            "kind": predictor.model.config.kind,
                            "frames": frames,
                            "seed": seed,
                            "world": world.to_list(),
                            "loss_before": before[predictor.path][w],
                            "loss_general": general[w],
                            "loss_own": own,
                            "share": (general[w] - own) / general[w],
                        }
                    )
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
