"""The RQN update's speed candidates side by side in one process (docs/speed.md, "The RQN's update: efficiency").

At the same sampled transitions per action (``replay_ratio``), what costs less is the one that samples more
transitions per CPU-second: batch B at the experiment config's agent and batch 2B (half the updates), each on a
replay of raw frames (before) and on the trainer's replay of the RQN's inputs (``RQNInputs``).
The four alternate in rounds, each for ``--seconds`` in all, one torch thread, the calling thread's CPU time
(``bench rqn``'s variant class); prints transitions/s and each over the frames replay at batch B, with the
efficiency (counted FLOP/s over the same products as ``torch.mm``, timed in the same rounds).

    PYTHONPATH=$PWD python scripts/ab_rqn_speed.py [--seconds S] [KEY=VALUE ...]   # overrides of configs/compare.yaml
"""

from __future__ import annotations

import argparse
import json

import torch

from physlearn.agents.rqn import RQNInputs
from physlearn.bench.concurrent import experiment_settings
from physlearn.bench.gemm import TimedGemms, flops, rqn_update_gemms
from physlearn.bench.rqn import ROUNDS, TimedUpdates, filled_replay


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=9.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("overrides", nargs="*")
    args = parser.parse_args()
    torch.set_num_threads(1)
    agent = experiment_settings(None, args.overrides).unit.rqn.agent
    replays = {"frames": filled_replay(args.seed), "encoded": filled_replay(args.seed, RQNInputs())}
    batches = (agent.batch_size, 2 * agent.batch_size)
    variants = {
        (name, batch): TimedUpdates(agent, batch, replay, args.seed)
        for batch in batches
        for name, replay in replays.items()
    }
    references = {
        batch: TimedGemms(rqn_update_gemms(batch, agent.hidden, agent.double), args.seed) for batch in batches
    }
    for _ in range(ROUNDS):
        for variant in variants.values():
            variant.run(args.seconds / ROUNDS)
        for reference in references.values():
            reference.run(args.seconds / ROUNDS)
    base = variants[("frames", agent.batch_size)].figures()["transitions_per_s"]
    result = {}
    for (name, batch), variant in variants.items():
        f = variant.figures()
        update_flops = flops(references[batch].gemms) * f["updates_per_s"]
        result[f"{name}_{batch}"] = {
            "transitions_per_s": round(f["transitions_per_s"]),
            "speedup": round(f["transitions_per_s"] / base, 3),
            "efficiency": round(update_flops / references[batch].flops_per_s, 3),
            "sample_ms": round(f["sample_ms"], 3),
            "update_ms": round(f["update_ms"], 3),
        }
        row = result[f"{name}_{batch}"]
        print(f"{name:8s} batch {batch:5d}: {row['transitions_per_s']:9,d} transitions/s  x{row['speedup']:.3f}")
    print(json.dumps(result), flush=True)


if __name__ == "__main__":
    main()
