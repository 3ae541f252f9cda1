"""Summarise scripts/identification.sh's sets: per method, play and frames, the mean over worlds (each world's seeds
averaged first) with its 95% t-interval, as a markdown table; with --json, the numbers too.

    python scripts/identification_summary.py runs/identification [--json runs/identification/summary.json]
"""

from __future__ import annotations

import argparse
import json
from collections import defaultdict
from pathlib import Path

import numpy as np

from physlearn.evaluation.identification import MEASURES
from physlearn.evaluation.statistics import mean_interval


def collect(root: Path) -> dict:
    """``values[measure][method][play][frames][world]`` -> the seeds' values."""
    values: dict = defaultdict(lambda: defaultdict(lambda: defaultdict(lambda: defaultdict(lambda: defaultdict(list)))))
    headroom: dict = defaultdict(list)
    for path in sorted(root.glob("identify_*/identification.json")):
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("root", type=Path)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    summary = summarise(collect(args.root))
    for measure in MEASURES:
        if measure in summary:
            print(f"\n{measure} (mean over worlds [95% t-interval], n worlds)\n")
            print(table(summary, measure))
    room = summary["headroom_world_specific"]
    if room["n"]:
        print(f"\nworld-specific headroom: {room['mean']:.3g} {room['ci']} over {room['n']} worlds")
    if args.json:
        args.json.write_text(json.dumps(summary, indent=1) + "\n")


if __name__ == "__main__":
    main()
