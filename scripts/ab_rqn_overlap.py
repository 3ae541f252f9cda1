"""The learner step with and without ``rqn_overlap``, side by side in one process (README, "The RQN's updates beside
the predictor step").

Two active-learning trainers at the experiment config's concurrent unit (``bench concurrent``'s settings), each with
its worker in this process; rounds alternate between them: play 6 chunks, then time their learner steps back to back
with the background updates settled in the time. Prints each side's frames/s per round, the CPU-seconds per second,
and the per-round ratio; a drift of the machine shows in both sides of a round alike.

    PYTHONPATH=$PWD python scripts/ab_rqn_overlap.py [--rounds N] [KEY=VALUE ...]   # overrides of configs/compare.yaml
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
from pathlib import Path

import numpy as np

from physlearn.bench.concurrent import (
    bench_config,
    experiment_settings,
    fresh_predictor,
    timed_learner_steps,
    warm_up,
)
from physlearn.devices import set_learner_threads
from physlearn.training.active import ActiveTrainer

CHUNKS_PER_ROUND = 6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=8)
    parser.add_argument("overrides", nargs="*")
    args = parser.parse_args()
    set_learner_threads(1)
    settings = experiment_settings(None, args.overrides)
    with tempfile.TemporaryDirectory() as tmp:
        predictor = fresh_predictor(Path(tmp), settings.model)
        trainers = {}
        for overlap in ("always", "never"):
            config = bench_config(settings, predictor, Path(tmp) / overlap, 1, 1, serial=True)
            trainers[overlap] = ActiveTrainer.from_config(dataclasses.replace(config, rqn_overlap=overlap), run=None)
        for trainer in trainers.values():  # past the RQN's warm-up
            warm_up(trainer)
        fps: dict[str, list[float]] = {key: [] for key in trainers}
        cpu: dict[str, list[float]] = {key: [] for key in trainers}
        for _ in range(args.rounds):
            for key, trainer in trainers.items():
                steps = timed_learner_steps(trainer, CHUNKS_PER_ROUND)
                fps[key].append(steps.frames / steps.wall)
                cpu[key].append(steps.cpu / steps.wall)
        for key in trainers:
            rounds = ", ".join(f"{x:,.0f}" for x in fps[key])
            median_cpu = np.median(cpu[key])
            print(f"{key}: median {np.median(fps[key]):,.0f} frames/s ({rounds}); CPU s per s {median_cpu:.2f}")
        ratios = np.array(fps["always"]) / np.array(fps["never"])
        print(f"always / never per round: {', '.join(f'{r:.2f}' for r in ratios)}; median {np.median(ratios):.3f}")
        for trainer in trainers.values():
            trainer.runner.shutdown()


if __name__ == "__main__":
    main()
