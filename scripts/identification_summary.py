"""Summarise scripts/identification.sh's sets: per method, play and frames, the mean over worlds (each world's seeds
averaged first) with its 95% t-interval, as a markdown table; with --json, the numbers too; with --plot, the
judgement curves per method and play beside people's lines. Several roots are pooled (e.g. the ideal observer run
on a subset of the same sets apart).

    python scripts/identification_summary.py runs/identification [runs/identification_ideal ...] \
        [--json runs/identification/summary.json] [--plot docs/images/conditioned_judgements.png]
"""

from __future__ import annotations

import argparse
import json
from collections import defaultdict
from pathlib import Path

import numpy as np

from physlearn.evaluation.identification import MEASURES, plot_accuracy
from physlearn.evaluation.statistics import mean_interval
from physlearn.observer.strategies import people


def collect(roots: list[Path]) -> dict:
    """``values[measure][method][play][frames][world]`` -> the seeds' values, over every root."""
    values: dict = defaultdict(lambda: defaultdict(lambda: defaultdict(lambda: defaultdict(lambda: defaultdict(list)))))
    headroom: dict = defaultdict(list)
    for path in sorted(p for root in roots for p in root.glob("identify_*/identification.json")):
        world, _seed, play = path.parent.name.removeprefix("identify_").split("_")
        result = json.loads(path.read_text())
        for trial in result["trials"]:
            for method, rows in trial["methods"].items():
                for frames, row in rows.items():
                    for measure in MEASURES:
                        values[measure][method][play][frames][world].append(row[measure])
            if "headroom" in trial:
                headroom[world].append(trial["headroom"]["headroom"])
    return {"values": values, "headroom": headroom}


def summarise(collected: dict) -> dict:
    out: dict = {}
    for measure, methods in collected["values"].items():
        for method, plays in methods.items():
            for play, frames in plays.items():
                for frame, worlds in frames.items():
                    stats = mean_interval([float(np.mean(v)) for v in worlds.values()])
                    out.setdefault(measure, {}).setdefault(method, {}).setdefault(play, {})[frame] = stats
    out["headroom_world_specific"] = mean_interval([float(np.mean(v)) for v in collected["headroom"].values()])
    return out


def table(summary: dict, measure: str) -> str:
    rows = []
    for method, plays in summary[measure].items():
        for play, frames in plays.items():
            order = sorted(frames, key=int)
            if not rows:
                rows += ["| method | play | " + " | ".join(order) + " |", "|---|---|" + "---|" * len(order)]
            cells = []
            for f in order:
                s = frames[f]
                ci = f" [{s['ci'][0]:.3g}, {s['ci'][1]:.3g}]" if s["ci"] else ""
                cells.append(f"{s['mean']:.3g}{ci} (n={s['n']})")
            rows.append(f"| {method} | {play} | " + " | ".join(cells) + " |")
    return "\n".join(rows)


def plot(summary: dict, path: Path) -> None:
    """Force and mass accuracy against frames, one curve per method and play (the ideal observer dashed)."""
    curves = {
        f"{method}, {play}": {
            question: {f: s["mean"] for f, s in summary[measure][method][play].items()}
            for question, measure in (("force", "force_accuracy"), ("mass", "mass_accuracy"))
        }
        for method, plays in summary["force_accuracy"].items()
        for play in plays
    }
    dashed = [name for name in curves if name.startswith("ideal")]
    title = "Judgement accuracy read from z, mean over held-out worlds"
    plot_accuracy(curves, people()["judgement_accuracy_experiment_1"], path, title, dashed)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("roots", type=Path, nargs="+")
    parser.add_argument("--json", type=Path)
    parser.add_argument("--plot", type=Path, help="the judgement curves (.png)")
    args = parser.parse_args()
    summary = summarise(collect(args.roots))
    for measure in MEASURES:
        if measure in summary:
            print(f"\n{measure} (mean over worlds [95% t-interval], n worlds)\n")
            print(table(summary, measure))
    room = summary["headroom_world_specific"]
    if room["n"]:
        print(f"\nworld-specific headroom: {room['mean']:.3g} {room['ci']} over {room['n']} worlds")
    if args.json:
        args.json.write_text(json.dumps(summary, indent=1) + "\n")
    if args.plot:
        plot(summary, args.plot)


if __name__ == "__main__":
    main()
