"""Generating trial sets: plan every trial in the driver, simulate shards on Ray workers.

The driver draws, from the config's seed, each trial's world setup, start state and whether it is
interactive and has forces; it groups trials into shards and gives each shard its own seed
(``SeedSequence(seed).spawn``) for the interactor. A shard is one Ray task: one
:class:`~physlearn.world.simulator.BatchedWorlds` running all its trials at once, returning the
shard's compressed bytes. So the bytes depend on the config alone, not on the number of workers
or the order they finish in. ``workers: 0`` runs the same shards in this process (serial mode).

**One writer, and a set replaced whole.** ``data generate`` holds the run lock (``run.lock``,
:class:`~physlearn.runs.RunLock`) in the set directory for as long as it writes, so a second process on the same
``--out`` is refused in one line naming the first. ``--overwrite`` on a directory holding a set writes the new set
beside it (``.<name>.replacing``) and swaps the two directories only when the new one is complete (one
``renameat2(RENAME_EXCHANGE)`` where the file system has it), so the old set stays readable until then and a
stopped replacement is finished by the same command.

**Interrupted sets resume.** Before the first shard, ``partial.json`` records the config; after each
shard is written, its sha256 and counts are added to it. ``manifest.json`` is written last, and only
then is ``partial.json`` removed, so a set is complete exactly when it has a manifest. Running the
same command again on a partial set (after SIGTERM, Ctrl-C or kill -9) keeps every shard whose bytes
match their recorded checksum, generates the rest, and gives the same bytes as an unbroken run. A stop
request lets the shards in flight finish, records them and raises :class:`~physlearn.runs.Stopped`.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import json
import os
import shutil
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import ray

from physlearn.atomic import write_bytes
from physlearn.config import config_to_dict, option
from physlearn.data.interactor import RandomInteractor
from physlearn.data.shards import (
    FORMAT,
    FORMAT_VERSION,
    MANIFEST,
    PARTIAL,
    read_partial,
    sha256,
    shard_bytes,
    shard_name,
    write_manifest,
    write_partial,
)
from physlearn.errors import InputError
from physlearn.progress import ProgressBar
from physlearn.ray_session import bounded_map, init_ray
from physlearn.runs import LOCK_FILE, RunLock, Stopped, check_writable_dir
from physlearn.world.constants import FRAMES_PER_ACTION, OPENING_FRAMES, TRIAL_FRAMES
from physlearn.world.layout import FRAME_SIZE
from physlearn.world.setups import HEAVY_CHOICES, PAIRS, STRENGTH_VALUES, WorldSetup, random_setup
from physlearn.world.simulator import MAX_WORLDS, BatchedWorlds
from physlearn.world.start_states import sample_start

#: Limits that keep a typo from becoming a crash or a machine-filling run: a set's frames are held in memory
#: when it is loaded (float32), and Ray is asked for ``workers`` CPUs.
MAX_TRIALS = 1_000_000
MAX_FRAMES_PER_TRIAL = 100_005
MAX_SET_FLOATS = 2_000_000_000  # 8 GB of float32: far beyond any set of the protocol (1000 x 1800 x 22 = 40M)
MAX_WORKERS = 256


@dataclass
class DataConfig:
    """What trials a set holds and how they are made."""

    name: str = option("train", "a label for the set, kept in the manifest")
    trials: int = option(1000, "number of trials", min=1, max=MAX_TRIALS)
    frames_per_trial: int = option(
        TRIAL_FRAMES,
        "frames per trial: 5 opening frames plus 5 per action",
        min=OPENING_FRAMES + FRAMES_PER_ACTION,
        max=MAX_FRAMES_PER_TRIAL,
    )
    interactive_fraction: float = option(
        0.3, "fraction of trials with the random interactor (the rest are passive)", min=0.0, max=1.0
    )
    no_force_fraction: float = option(
        0.3,
        "fraction of trials whose pair strengths are all zero, drawn independently of interaction",
        min=0.0,
        max=1.0,
    )
    setup: list[Any] = option(
        [], "a fixed world setup [AB, AC, AD, BC, BD, CD, heavy] for every trial; empty: a random setup per trial"
    )
    exclude_setups: list[Any] = option(
        [], "setups random trials must not use (the held-out worlds of the active-learning experiments)"
    )
    seed: int = option(0, "seed of everything random in the set", min=0, max=2**32 - 1)
    trials_per_shard: int = option(
        50, "trials per shard file and per Ray task (they run in one batched space)", min=1, max=MAX_WORLDS
    )
    workers: int = option(
        2, "Ray tasks run at once (CPUs asked of Ray); 0 runs serially in this process", min=0, max=MAX_WORKERS
    )

    def validate(self) -> None:
        if (self.frames_per_trial - OPENING_FRAMES) % FRAMES_PER_ACTION:
            raise InputError(
                "frames_per_trial",
                f"{self.frames_per_trial} is not {OPENING_FRAMES} + {FRAMES_PER_ACTION} x actions "
                f"(e.g. {TRIAL_FRAMES})",
            )
        if self.trials * self.frames_per_trial * FRAME_SIZE > MAX_SET_FLOATS:
            raise InputError(
                "trials",
                f"{self.trials} trials x {self.frames_per_trial} frames would need more than "
                f"{MAX_SET_FLOATS * 4 // 10**9} GB in memory",
            )
        if self.setup:
            WorldSetup.parse(self.setup, "setup")
        excluded = {WorldSetup.parse(x, f"exclude_setups[{k}]") for k, x in enumerate(self.exclude_setups)}
        if not self.setup:
            self._check_setups_left(excluded)

    def _check_setups_left(self, excluded: set[WorldSetup]) -> None:
        """Random trials redraw an excluded setup, so exclusions must leave one to draw (else it would never end)."""
        no_force_trials = int(round(self.no_force_fraction * self.trials))
        zero_force_setups = len(HEAVY_CHOICES)
        if no_force_trials and sum(not s.has_forces for s in excluded) >= zero_force_setups:
            raise InputError(
                "exclude_setups",
                f"excludes all {zero_force_setups} setups without forces, "
                f"but no_force_fraction asks for {no_force_trials} such trials",
            )
        all_setups = len(STRENGTH_VALUES) ** len(PAIRS) * len(HEAVY_CHOICES)
        if no_force_trials < self.trials and len(excluded) >= all_setups:
            raise InputError(
                "exclude_setups", f"excludes all {all_setups} setups: no setup is left for the random trials"
            )

    @property
    def n_actions(self) -> int:
        return (self.frames_per_trial - OPENING_FRAMES) // FRAMES_PER_ACTION


@dataclass
class ShardPlan:
    """Everything one worker needs to simulate one shard."""

    index: int
    seed: int
    n_actions: int
    setups: list[list[Any]]
    starts: list[dict]
    interactive: list[bool]


def _exact_flags(rng: np.random.Generator, n: int, fraction: float) -> np.ndarray:
    """``round(fraction * n)`` trues in random positions."""
    flags = np.zeros(n, dtype=bool)
    flags[rng.permutation(n)[: int(round(fraction * n))]] = True
    return flags


def plan_shards(config: DataConfig) -> list[ShardPlan]:
    """Draw every trial's setup, start state and flags from the config seed; group them into shards."""
    config.validate()
    root = np.random.SeedSequence(config.seed)
    plan_seed, *_ = root.spawn(1)
    rng = np.random.default_rng(plan_seed)
    n = config.trials
    interactive = _exact_flags(rng, n, config.interactive_fraction)
    no_force = _exact_flags(rng, n, config.no_force_fraction)
    fixed = WorldSetup.parse(config.setup, "setup") if config.setup else None
    excluded = {WorldSetup.parse(x) for x in config.exclude_setups}
    setups, starts = [], []
    for k in range(n):
        if fixed is not None:
            setups.append(fixed)
        else:
            setup = random_setup(rng, with_forces=not no_force[k])
            while setup in excluded:
                setup = random_setup(rng, with_forces=not no_force[k])
            setups.append(setup)
        starts.append(sample_start(rng).to_dict())
    n_shards = -(-n // config.trials_per_shard)
    shard_seeds = np.random.SeedSequence([config.seed, 1]).generate_state(n_shards)
    plans = []
    for s in range(n_shards):
        part = slice(s * config.trials_per_shard, min(n, (s + 1) * config.trials_per_shard))
        plans.append(
            ShardPlan(
                s,
                int(shard_seeds[s]),
                config.n_actions,
                [x.to_list() for x in setups[part]],
                starts[part],
                [bool(v) for v in interactive[part]],
            )
        )
    return plans


def simulate_shard(plan: ShardPlan) -> dict[str, Any]:
    """Run one shard's trials together; returns its bytes and summary counts."""
    from physlearn.world.start_states import StartState

    n = len(plan.setups)
    setups = [WorldSetup.parse(s) for s in plan.setups]
    starts = [StartState(np.asarray(s["pos"]), np.asarray(s["vel"])) for s in plan.starts]
    worlds = BatchedWorlds(n)
    worlds.reset_worlds(np.arange(n), setups, starts)
    interactor = RandomInteractor(n, np.random.default_rng(plan.seed))
    active = np.asarray(plan.interactive, dtype=bool)
    interactor.reset(np.arange(n), active)
    frames = np.empty((n, OPENING_FRAMES + FRAMES_PER_ACTION * plan.n_actions, FRAME_SIZE))
    worlds.run_opening(frames[:, :OPENING_FRAMES])
    for t in range(plan.n_actions):
        actions = interactor.act(worlds.cursor_pos, worlds.cursor_vel, worlds.pos, worlds.vel, worlds.held)
        start = OPENING_FRAMES + FRAMES_PER_ACTION * t
        worlds.step_action(actions, frames[:, start : start + FRAMES_PER_ACTION])
    forces = np.array([s.has_forces for s in setups], dtype=bool)
    data = shard_bytes({"frames": frames.astype(np.float32), "interactive": active, "forces": forces})
    return {
        "index": plan.index,
        "bytes": data,
        "grabs": int(interactor.grabs.sum()),
        "releases": int(interactor.releases.sum()),
        "throws": int(interactor.throws.sum()),
    }


def _run_serial(plans: list[ShardPlan], on_done: Callable[[dict], None], stop: Callable[[], bool]) -> None:
    for plan in plans:
        if stop():
            return
        on_done(simulate_shard(plan))


def _run_ray(plans: list[ShardPlan], workers: int, on_done: Callable[[dict], None], stop: Callable[[], bool]) -> None:
    init_ray(num_cpus=workers)
    # At most ``workers`` shards in flight keeps the object store small (a shard is a few MB). On a stop request
    # no new shard starts; those in flight finish and are kept.
    try:
        for result in bounded_map(simulate_shard, plans, max_in_flight=workers, stop=stop):
            on_done(result)
    except ray.exceptions.RayError:
        if not stop():  # a Ctrl-C reaches the workers too: a shard lost while stopping is simply not kept
            raise


def set_identity(config: DataConfig) -> dict[str, Any]:
    """What the set's bytes depend on: the config without ``workers`` (kept in the manifest and partial.json)."""
    return {k: v for k, v in config_to_dict(config).items() if k != "workers"}


def _set_files(out: Path) -> list[Path]:
    """The files a set (complete or partial) consists of, with temporary files a kill left behind."""
    patterns = (MANIFEST, PARTIAL, "shard_*.npz", ".shard_*.npz", ".manifest.*.json", ".partial.*.json")
    return [path for pattern in patterns for path in out.glob(pattern)]


def _contents(out: Path) -> list[Path]:
    """What a set directory holds besides its lock (``run.lock`` and the lock's temporary files)."""
    if not out.exists():
        return []
    return [p for p in out.iterdir() if p.name != LOCK_FILE and not p.name.startswith(f".{LOCK_FILE}.")]


def _is_set(out: Path) -> bool:
    return (out / MANIFEST).exists() or (out / PARTIAL).exists()


def _kept_shards(out: Path, config: DataConfig, overwrite: bool) -> dict[int, dict]:
    """The finished shards of a partial set of this config (checksums verified); {} for a new set.

    A complete set, a partial set of another config, or a folder that is not a set is refused, unless
    ``overwrite`` (for a set) removes it first.
    """
    if not _contents(out):
        return {}
    if _is_set(out) and overwrite:
        for path in _set_files(out):
            path.unlink()
        if not _contents(out):
            return {}
    if (out / MANIFEST).exists():
        raise InputError(str(out), "already holds a complete trial set; choose a new directory or pass --overwrite")
    if not (out / PARTIAL).exists():
        raise InputError(str(out), "is not empty and not a trial set; choose a new directory (nothing is overwritten)")
    partial = read_partial(out)
    if partial["config"] != json.loads(json.dumps(set_identity(config))):
        differ = sorted(
            k
            for k in set(partial["config"]) | set(set_identity(config))
            if partial["config"].get(k) != json.loads(json.dumps(set_identity(config))).get(k)
        )
        raise InputError(
            str(out),
            f"holds a partial set of another config (differs in {', '.join(differ)}); "
            "re-run with that config, or pass --overwrite",
        )
    kept = {}
    for index, entry in partial["shards"].items():
        path = out / shard_name(index)
        if path.exists() and sha256(path.read_bytes()) == entry["sha256"]:
            kept[index] = entry
    for pattern in (".shard_*.npz", ".partial.*.json", ".manifest.*.json"):
        for path in out.glob(pattern):
            path.unlink()  # the temporary file of a write the killed process did not finish
    return kept


def generate(
    config: DataConfig,
    out: str | Path,
    progress: bool = True,
    stop: Callable[[], bool] | None = None,
    overwrite: bool = False,
) -> dict[str, Any]:
    """Write the set of ``config`` to ``out`` (resuming a partial set of the same config); returns the manifest.

    ``stop`` (e.g. a :class:`~physlearn.runs.StopRequested`) is polled between shards; when it turns true the
    shards in flight are finished and recorded, and :class:`~physlearn.runs.Stopped` is raised.
    """
    out = Path(out)
    plans = plan_shards(config)
    check_writable_dir(out, "set directory")
    created = not out.exists()
    _make_dir(out)
    lock = RunLock(out)
    try:
        lock.acquire()
        if overwrite and _is_set(out):
            return _replace_set(config, out, plans, progress, stop)
        return _write_set(config, out, plans, progress, stop, overwrite)
    finally:
        lock.release()
        if created and not _contents(out):
            shutil.rmtree(out, ignore_errors=True)


def _make_dir(path: Path) -> None:
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(str(path), f"cannot create the set directory: {exc.strerror}") from None


def staging_dir(out: Path) -> Path:
    """Where ``--overwrite`` writes the set that replaces the one in ``out`` (hidden, beside it)."""
    return out.parent / f".{out.name}.replacing"


def _replace_set(
    config: DataConfig, out: Path, plans: list[ShardPlan], progress: bool, stop: Callable[[], bool] | None
) -> dict[str, Any]:
    """Write the new set beside ``out`` and swap it in only when it is complete: ``out`` keeps the old set until then.

    A staged set of another config (a replacement stopped and then asked for differently) is started again; one of
    this config is finished, so a stopped ``--overwrite`` is completed by the same command.
    """
    staging = staging_dir(out)
    _make_dir(staging)
    lock = RunLock(staging)
    try:
        lock.acquire()
        manifest = _write_set(
            config,
            staging,
            plans,
            progress,
            stop,
            overwrite=_is_set(staging) and not ((staging / PARTIAL).exists() and _partial_matches(staging, config)),
        )
        _exchange(staging, out)
    finally:
        lock.release()
    shutil.rmtree(staging, ignore_errors=True)  # the old set, after the exchange
    return manifest


def _partial_matches(out: Path, config: DataConfig) -> bool:
    try:
        return read_partial(out)["config"] == json.loads(json.dumps(set_identity(config)))
    except InputError:
        return False


#: ``renameat2``'s flag that swaps two paths in one step (Linux >= 3.15, on ext4, tmpfs, xfs, btrfs).
_RENAME_EXCHANGE = 2
_AT_FDCWD = -100


def _exchange(a: Path, b: Path) -> None:
    """Swap directories ``a`` and ``b``: atomically with ``renameat2``, else with two renames (a reader may then find
    ``b`` missing for a moment, never half a set)."""
    libc = ctypes.CDLL(ctypes.util.find_library("c"), use_errno=True)
    renameat2 = getattr(libc, "renameat2", None)
    if renameat2 is not None:
        if renameat2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
            return
    aside = a.with_name(a.name + ".old")
    os.rename(b, aside)
    os.rename(a, b)
    os.rename(aside, a)


def _write_set(
    config: DataConfig,
    out: Path,
    plans: list[ShardPlan],
    progress: bool,
    stop: Callable[[], bool] | None,
    overwrite: bool,
) -> dict[str, Any]:
    """Write (or finish) the set of ``config`` in the locked directory ``out``."""
    kept = _kept_shards(out, config, overwrite)
    if config.workers > 0:
        init_ray(num_cpus=config.workers)  # before the first write: a failed start leaves nothing behind
    results: dict[int, dict] = dict(kept)
    write_partial(out, set_identity(config), results)
    todo = [plan for plan in plans if plan.index not in results]
    bar = ProgressBar(config.trials, f"data {config.name}", "trial", enabled=progress)
    bar.show(config.trials - sum(len(p.setups) for p in todo))
    stopping = (lambda: bool(stop)) if stop is not None else (lambda: False)

    def on_done(result: dict) -> None:
        write_bytes(out / shard_name(result["index"]), result["bytes"])
        results[result["index"]] = {k: v for k, v in result.items() if k not in ("bytes", "index")} | {
            "sha256": sha256(result["bytes"]),
            "size": len(result["bytes"]),
        }
        write_partial(out, set_identity(config), results)
        bar.advance(len(plans[result["index"]].setups))

    if config.workers == 0:
        _run_serial(todo, on_done, stopping)
    else:
        _run_ray(todo, config.workers, on_done, stopping)
    bar.close()
    if len(results) < len(plans):
        raise Stopped(
            f"{out}: {len(results)} of {len(plans)} shards written (a partial set); "
            "run the same command again to finish it"
        )
    shards = []
    for plan in plans:
        r = results[plan.index]
        shards.append(
            {
                "file": shard_name(plan.index),
                "trials": len(plan.setups),
                "sha256": r["sha256"],
                "bytes": r["size"],
                "seed": plan.seed,
            }
        )
    interactive = [f for p in plans for f in p.interactive]
    setups = [s for p in plans for s in p.setups]
    forces = [WorldSetup.parse(s).has_forces for s in setups]
    manifest = {
        "format": FORMAT,
        "version": FORMAT_VERSION,
        "name": config.name,
        "config": set_identity(config),
        "seed": config.seed,
        "trials": config.trials,
        "frames_per_trial": config.frames_per_trial,
        "frame_size": FRAME_SIZE,
        "dtype": "float32",
        "counts": {
            "interactive": int(sum(interactive)),
            "passive": int(len(interactive) - sum(interactive)),
            "with_forces": int(sum(forces)),
            "no_forces": int(len(forces) - sum(forces)),
            "distinct_setups": len({str(s) for s in setups}),
            "grabs": sum(results[p.index]["grabs"] for p in plans),
            "releases": sum(results[p.index]["releases"] for p in plans),
            "throws": sum(results[p.index]["throws"] for p in plans),
        },
        "shards": shards,
        "setups": setups,
        "interactive": interactive,
    }
    write_manifest(out, manifest)
    (out / PARTIAL).unlink()  # the set is complete: the manifest is written
    return manifest
