"""``physlearn data``: generate trial sets on Ray and summarise them."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from physlearn.cli.options import add_config_keys_to_help, add_config_options, add_print_config


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "data", help="trial sets: generate (on Ray) and inspect", description="Trial sets for the world predictor."
    )
    sub = parser.add_subparsers(dest="data_command", metavar="ACTION", parser_class=type(parser))
    sub.required = True

    gen = sub.add_parser(
        "generate",
        help="simulate a trial set across Ray workers",
        description="Simulate a trial set (shards + manifest) across Ray workers.",
    )
    add_config_options(
        gen, config_help="data config YAML, e.g. configs/data/train.yaml (required)", example="trials=200"
    )
    gen.add_argument(
        "--out", help="output directory: new, empty, or a partial set of the same config to finish (required)"
    )
    add_print_config(gen, _data_config)
    gen.set_defaults(handler=_generate)
    add_config_keys_to_help(gen, "physlearn.data.generate:DataConfig")

    ins = sub.add_parser(
        "inspect",
        help="summarise a trial set",
        description="Summarise a trial set: trials, frames, setups, loss weights.",
    )
    ins.add_argument("dir", help="trial set directory")
    ins.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    ins.set_defaults(handler=_inspect)


def _data_config(args):
    from physlearn.config import load_config
    from physlearn.data.generate import DataConfig

    return load_config(DataConfig, args.config, args.overrides)


def _generate(args) -> int:
    from physlearn.data.generate import generate
    from physlearn.errors import InputError
    from physlearn.progress import wanted
    from physlearn.runs import graceful_stop

    for option, value in (("--config", args.config), ("--out", args.out)):
        if not value:
            raise InputError(option, "is required")
    config = _data_config(args)
    config.validate()
    with graceful_stop() as stop:
        manifest = generate(config, args.out, progress=wanted(args.no_progress), stop=stop, overwrite=args.overwrite)
    counts = manifest["counts"]
    print(
        f"wrote {manifest['trials']} trials x {manifest['frames_per_trial']} frames in {len(manifest['shards'])} "
        f"shards to {args.out} "
        f"({counts['interactive']} interactive, {counts['no_forces']} without forces, {counts['grabs']} grabs, "
        f"{counts['throws']} throws)"
    )
    return 0


def summarise(directory: str | Path) -> dict:
    from physlearn.data.shards import load_trials
    from physlearn.data.windows import WindowedSamples, element_stds
    from physlearn.world.layout import HELD

    trials = load_trials(directory)
    stds = element_stds(trials.frames)
    held = trials.frames[..., HELD].max(axis=-1) > 0.5
    manifest = trials.manifest
    return {
        "dir": str(directory),
        "name": manifest.get("name"),
        "seed": manifest.get("seed"),
        "trials": trials.n_trials,
        "frames_per_trial": trials.n_frames,
        "frames": int(trials.n_trials * trials.n_frames),
        "windows": len(WindowedSamples(trials.frames)),
        "interactive": int(trials.interactive.sum()),
        "passive": int((~trials.interactive).sum()),
        "with_forces": int(trials.forces.sum()),
        "no_forces": int((~trials.forces).sum()),
        "distinct_setups": len({json.dumps(s) for s in manifest.get("setups", [])}),
        "held_fraction_interactive": float(held[trials.interactive].mean()) if trials.interactive.any() else 0.0,
        "grabs": int(np.sum(held[:, 1:] & ~held[:, :-1])),
        "shards": len(manifest["shards"]),
        "bytes": int(sum(s.get("bytes", 0) for s in manifest["shards"])),
        "mean_std": {k: float(v) for k, v in zip(("x", "y", "vx", "vy"), stds)},
        "loss_weights": {k: float(v) for k, v in zip(("x", "y", "vx", "vy"), stds / stds.sum())},
    }


def _inspect(args) -> int:
    summary = summarise(args.dir)
    if args.json:
        print(json.dumps(summary))
        return 0
    print(f"{summary['dir']}: set {summary['name']!r}, seed {summary['seed']}, checksums verified")
    print(
        f"  trials      {summary['trials']} x {summary['frames_per_trial']} frames = {summary['frames']:,} frames, "
        f"{summary['windows']:,} windows"
    )
    print(
        f"  interaction {summary['passive']} passive, {summary['interactive']} interactive ({summary['grabs']} grabs; "
        f"a puck held {100 * summary['held_fraction_interactive']:.1f}% of interactive frames)"
    )
    print(
        f"  forces      {summary['with_forces']} with forces, {summary['no_forces']} without; "
        f"{summary['distinct_setups']} distinct setups"
    )
    print(f"  storage     {summary['shards']} shards, {summary['bytes'] / 1e6:.1f} MB")
    print("  loss weights (Table 3.1 form; the dissertation's: x 0.2676, y 0.1658, vx 0.2811, vy 0.2855)")
    print("    element  mean std  weight")
    for key in ("x", "y", "vx", "vy"):
        print(f"    {key:<7}  {summary['mean_std'][key]:8.4f}  {summary['loss_weights'][key]:.4f}")
    print(f"    sum      {sum(summary['mean_std'].values()):8.4f}  1")
    return 0
