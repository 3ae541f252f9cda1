"""Where the relational model's free-motion rule holds, and what it changes (README, "The free-motion rule").

Two measurements on a test set's windows:

1. The rule alone (damped velocity plus the last step's force, no learned forces) against the truth, by the
   puck's nearest wall or rim (``nearest_surface`` over the last two frames and a free step from each), for
   pucks not held: where it is exact, and so where the gate may shut.
2. With checkpoints given: each model's and constant velocity's 1-frame position error per puck-window, split by
   whether the gate is shut.

    python scripts/free_motion_gate.py runs/table_6_1/test [CKPT ...] [--windows 200000]
"""

from __future__ import annotations

import argparse

import numpy as np
import torch

from physlearn.data.shards import load_trials
from physlearn.data.windows import WindowedSamples
from physlearn.evaluation.predictor_table import load_predictor
from physlearn.models.baselines import constant_velocity
from physlearn.models.relational import (
    FREE_DAMPING_FACTOR,
    contact_gate,
    free_step_velocity,
    nearest_surface_over_steps,
)
from physlearn.world.constants import N_PUCKS
from physlearn.world.layout import HELD, POS, VEL, puck_view

#: Bin edges (m) of the nearest-surface distance.
EDGES = (-1.0, 0.0, 0.005, 0.01, 0.02, 0.03, 0.05, 0.1, 0.2, 0.5, 10.0)
#: Windows per forward pass of a model (its per-pair tensors at width 64 take about 3 KB a window).
CHUNK = 20_000


def rule_alone(x: torch.Tensor, y: torch.Tensor) -> None:
    truth = y[..., VEL]
    rule_error = (free_step_velocity(x) - truth).norm(dim=-1) * 1000  # mm/s
    cv_error = (puck_view(x[:, -1])[..., VEL] * FREE_DAMPING_FACTOR - truth).norm(dim=-1) * 1000
    nearest = nearest_surface_over_steps(x)
    free = x[..., HELD].amax(dim=1) == 0
    print("the rule alone, pucks not held, by nearest wall or rim (velocity error, mm/s)")
    print("  distance (m)      share   rule mean   rule p99   rule max   constant velocity mean")
    for low, high in zip(EDGES[:-1], EDGES[1:], strict=True):
        band = free & (nearest >= low) & (nearest < high)
        if band.any():
            e = rule_error[band]
            print(
                f"  [{low:5.3f}, {high:5.3f})  {band.float().mean():6.3f}  {e.mean():9.2f}  {e.quantile(0.99):9.2f}"
                f"  {e.max():9.1f}  {cv_error[band].mean():9.2f}"
            )


def by_gate(x: torch.Tensor, y: torch.Tensor, checkpoints: list[str]) -> None:
    shut = contact_gate(x)[..., 0] == 0
    print(f"\n1-frame position error (mm) per puck-window; gate shut in {shut.float().mean():.3f} of them")
    rows = [("constant velocity", constant_velocity(x))]
    for path in checkpoints:
        loaded = load_predictor(path)
        with torch.no_grad():
            predicted = torch.cat([loaded.model(chunk) for chunk in x.split(CHUNK)])
        rows.append((f"{loaded.label}: {path}", predicted))
    for name, predicted in rows:
        error = (predicted.reshape(-1, N_PUCKS, 4)[..., POS] - y[..., POS]).norm(dim=-1) * 1000
        shut_mean, open_mean = error[shut].mean(), error[~shut].mean()
        print(f"  all {error.mean():.3f}  gate shut {shut_mean:.4f}  gate open {open_mean:.3f}  {name}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("data", help="a test set directory")
    parser.add_argument("checkpoints", nargs="*", help="predictor checkpoints to split by the gate")
    parser.add_argument("--windows", type=int, default=200_000, help="random windows to score")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    torch.set_num_threads(1)
    samples = WindowedSamples(load_trials(args.data).frames)
    index = np.sort(samples.epoch_order(np.random.default_rng(args.seed), args.windows))
    x, y = (torch.from_numpy(a) for a in samples.batch(index))
    y = y.reshape(len(y), N_PUCKS, 4)
    rule_alone(x, y)
    if args.checkpoints:
        by_gate(x, y, args.checkpoints)


if __name__ == "__main__":
    main()
