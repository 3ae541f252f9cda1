"""Figures of experimenter runs (docs/experimenter.md): training curves and held-out identification against time.

    python scripts/experimenter_figures.py --out docs/images/experimenter RUN_DIR [RUN_DIR ...]

Writes OUT_training.png (reward per episode and the learner's identification at each episode's end, against
episodes, one line per run) and OUT_heldout.png (force and mass accuracy against actions played on the held-out
worlds, per agent of each run's summary.json), and prints each run's held-out table as Markdown.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def metrics(run: Path) -> list[dict]:
    return [json.loads(line) for line in (run / "metrics.jsonl").read_text().splitlines() if line.strip()]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path)
    parser.add_argument("--out", required=True)
    args = parser.parse_args()
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
    for run in args.runs:
        lines = metrics(run)
        steps = [line["step"] for line in lines]
        for ax, key in zip(axes, ("reward_per_episode", "force_accuracy_at_end", "mass_accuracy_at_end")):
            ax.plot(steps, [line[f"experimenter/{key}"] for line in lines], label=run.name)
            ax.set_title(key.replace("_", " "))
            ax.set_xlabel("episodes")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(f"{args.out}_training.png", dpi=110)
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    for run in args.runs:
        summary = json.loads((run / "summary.json").read_text())["evaluation"]
        print(f"\n{run.name}: held-out worlds {len(summary['worlds'])}")
        print("| agent | " + " | ".join(f"{a} actions" for a in summary["random"]["curve"]) + " | share noisy TV |")
        print("|---" * (len(summary["random"]["curve"]) + 2) + "|")
        for agent in ("experimenter", "random", "passive"):
            curve = summary[agent]["curve"]
            cells = [f"{c['force_accuracy']:.2f} / {c['mass_accuracy']:.2f}" for c in curve.values()]
            share = summary[agent].get("noisy_tv_share")
            print(f"| {agent} | " + " | ".join(cells) + f" | {'' if share is None else f'{share:.2f}'} |")
            x = [int(a) for a in curve]
            style = "-" if agent == "experimenter" else "--" if agent == "random" else ":"
            label = f"{run.name}: {agent}"
            axes[0].plot(x, [c["force_accuracy"] for c in curve.values()], style, marker="o", label=label)
            axes[1].plot(x, [c["mass_accuracy"] for c in curve.values()], style, marker="o", label=label)
    for ax, title in zip(axes, ("force accuracy", "mass accuracy")):
        ax.set_xscale("log")
        ax.set_xlabel("actions played (5 frames each)")
        ax.set_title(f"held out: {title}")
    axes[1].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(f"{args.out}_heldout.png", dpi=110)


if __name__ == "__main__":
    main()
