"""The world predictor's online training step before and after issue 13's speed work, side by side.

README, "The relational predictor", "Speed in the actor-learner". The step is ``OnlinePredictor.train``'s: forward
with the loss before, backward, Adam, a second forward for the loss after, at batch 256. "Before" is the relational
model of a git archive of the merged commit with default Adam and ``no_grad`` for the loss after the update; "now"
is this tree's model with fused Adam and ``inference_mode``. Both start from the same weights; rounds of 10 steps
alternate, timed in CPU seconds of one torch thread, so the neighbours' load costs neither side.

    git archive 4e9bb08 physlearn | (mkdir -p runs/basecode && tar -x -C runs/basecode)
    PYTHONPATH=$PWD nice -n 5 python scripts/compare_relational_step.py --width 64 --rounds 6
    PYTHONPATH=$PWD nice -n 5 python scripts/compare_relational_step.py --lstm 128 --rounds 6
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
import time
from pathlib import Path

import torch

from physlearn.models.factory import ModelConfig
from physlearn.models.lstm import WorldPredictor, weighted_loss
from physlearn.models.relational import RelationalConfig, RelationalPredictor

BATCH = 256
STEPS_PER_ROUND = 10
OLD_RELATIONAL = Path("runs/basecode/physlearn/models/relational.py")


def old_relational_class():
    """The merged commit's RelationalPredictor, loaded from the archive under its own module name."""
    spec = importlib.util.spec_from_file_location("merged_relational", OLD_RELATIONAL)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up while the class is made
    spec.loader.exec_module(module)
    return module.RelationalPredictor


def step(model, optimizer, x, y, weights, after_mode) -> None:
    per_sample = weighted_loss(model(x), y, weights, reduce=False)
    optimizer.zero_grad(set_to_none=True)
    per_sample.mean().backward()
    optimizer.step()
    with after_mode():
        weighted_loss(model(x), y, weights, reduce=False)


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    size = parser.add_mutually_exclusive_group(required=True)
    size.add_argument("--width", type=int, help="relational predictor of this width")
    size.add_argument("--lstm", type=int, help="Additive LSTM of this hidden size (only the step's changes differ)")
    parser.add_argument("--rounds", type=int, default=6)
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    torch.manual_seed(0)
    if args.width is not None:
        config = ModelConfig(kind="relational", relational=RelationalConfig(width=args.width))
        before, now, label = old_relational_class()(config), RelationalPredictor(config), f"relational {args.width}"
    else:
        config = ModelConfig(kind="additive", hidden=args.lstm)
        before, now, label = WorldPredictor(config), WorldPredictor(config), f"Additive LSTM-{args.lstm}"
    now.load_state_dict(before.state_dict())
    x, y, weights = torch.rand(BATCH, 5, 22) * 3 + 0.5, torch.randn(BATCH, 16), torch.full((4,), 0.25)
    with torch.no_grad():
        print(f"max |before - now| of the output: {float((before(x) - now(x)).abs().max()):.2g}")
    sides = {
        "before": (before, torch.optim.Adam(before.parameters(), lr=3e-4), torch.no_grad),
        "now": (now, torch.optim.Adam(now.parameters(), lr=3e-4, fused=True), torch.inference_mode),
    }
    cpu = dict.fromkeys(sides, 0.0)
    for _ in range(args.rounds):
        for name, (model, optimizer, after_mode) in sides.items():
            began = time.thread_time()
            for _ in range(STEPS_PER_ROUND):
                step(model, optimizer, x, y, weights, after_mode)
            cpu[name] += time.thread_time() - began
    samples = BATCH * STEPS_PER_ROUND * args.rounds
    print(
        f"{label}, batch {BATCH}: before {samples / cpu['before']:,.0f} samples per CPU-s, now "
        f"{samples / cpu['now']:,.0f}, ratio {cpu['before'] / cpu['now']:.2f}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
