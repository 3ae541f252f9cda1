"""``physlearn bench predictor``: predictor training samples/s at batch 1 against batch 1024.

Both variants train the same Additive predictor (hidden 22) with Adam on the weighted loss, on
random frames (the speed does not depend on the data), with torch limited to one thread for both
so the ratio measures batching, not parallelism. Each runs for ``--seconds`` (default 3).
"""

from __future__ import annotations

import time

import numpy as np
import torch

from physlearn.bench import print_result, print_table
from physlearn.data.windows import INPUT_FRAMES, WindowedSamples
from physlearn.models.predictor import ModelConfig, WorldPredictor, weighted_loss
from physlearn.world.layout import FRAME_SIZE

BATCHES = (1, 1024)


def _train_sps(batch: int, seconds: float, seed: int) -> float:
    rng = np.random.default_rng(seed)
    frames = rng.normal(size=(8, 400, FRAME_SIZE)).astype(np.float32)
    samples = WindowedSamples(frames)
    torch.manual_seed(seed)
    model = WorldPredictor(ModelConfig())
    optimizer = torch.optim.Adam(model.parameters(), lr=1e-4)
    weights = torch.full((4,), 0.25)

    def step() -> None:
        x, y = samples.batch(rng.integers(0, len(samples), size=batch))
        loss = weighted_loss(model(torch.from_numpy(x)), torch.from_numpy(y), weights)
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()

    for _ in range(5):
        step()
    n, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        step()
        n += 1
    return n * batch / (time.perf_counter() - start)


def run(args) -> int:
    seconds = args.seconds if args.seconds is not None else 3.0
    previous = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        sps = {b: _train_sps(b, seconds, args.seed) for b in BATCHES}
    finally:
        torch.set_num_threads(previous)
    print(f"predictor training step (Additive, LSTM 22, {INPUT_FRAMES}-frame windows, Adam), torch threads = 1 for both")
    print_table(["batch", "samples/s", "steps/s"], [[b, sps[b], sps[b] / b] for b in BATCHES])
    print_result({"bench": "predictor", "batch1_sps": round(sps[1], 1), "batched_sps": round(sps[1024], 1), "ratio": round(sps[1024] / sps[1], 1), "batch": 1024, "threads": 1})
    return 0
