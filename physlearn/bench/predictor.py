"""``physlearn bench predictor``: predictor training samples/s at batch 1 against batch 1024, for each model kind.

Every variant trains a predictor with Adam on the weighted loss, on random frames (the speed does
not depend on the data): the Additive LSTM (hidden 22, the dissertation's) and the relational model
(default width). Torch is limited to one thread for all, so the ratio measures batching, not
parallelism, and time is the calling thread's CPU time, so a neighbour's load on the shared
machine costs neither side. The variants alternate in rounds (``--seconds`` per variant in all,
default 3), so a change of machine state hits both batch sizes alike.
"""

from __future__ import annotations

import time

import numpy as np
import torch

from physlearn.bench import print_result, print_table
from physlearn.data.windows import INPUT_FRAMES, WindowedSamples
from physlearn.models.factory import ModelConfig, build_predictor, describe
from physlearn.models.lstm import weighted_loss
from physlearn.world.layout import FRAME_SIZE

BATCHES = (1, 1024)
KINDS = ("additive", "relational")
ROUNDS = 3


class _Trainer:
    """One predictor, its optimiser and a source of random windows; ``steps`` trains and reports CPU seconds."""

    def __init__(self, kind: str, batch: int, seed: int):
        self.rng = np.random.default_rng(seed)
        self.samples = WindowedSamples(self.rng.normal(size=(8, 400, FRAME_SIZE)).astype(np.float32))
        torch.manual_seed(seed)
        self.model = build_predictor(ModelConfig(kind=kind))
        self.optimizer = torch.optim.Adam(self.model.parameters(), lr=1e-4)
        self.weights = torch.full((4,), 0.25)
        self.batch = batch
        self.samples_done, self.seconds = 0, 0.0
        self.train_for(0.0)  # warm-up steps, not counted

    def _step(self) -> None:
        x, y = self.samples.batch(self.rng.integers(0, len(self.samples), size=self.batch))
        loss = weighted_loss(self.model(torch.from_numpy(x)), torch.from_numpy(y), self.weights)
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        self.optimizer.step()

    def train_for(self, seconds: float) -> None:
        if seconds <= 0.0:
            for _ in range(3):
                self._step()
            return
        start = time.thread_time()
        n = 0
        while time.thread_time() - start < seconds:
            self._step()
            n += 1
        self.seconds += time.thread_time() - start
        self.samples_done += n * self.batch

    @property
    def samples_per_s(self) -> float:
        return self.samples_done / self.seconds


def run(args) -> int:
    seconds = args.seconds if args.seconds is not None else 3.0
    previous = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        trainers = {(kind, b): _Trainer(kind, b, args.seed) for kind in KINDS for b in BATCHES}
        for _ in range(ROUNDS):
            for trainer in trainers.values():
                trainer.train_for(seconds / ROUNDS)
    finally:
        torch.set_num_threads(previous)
    sps = {key: t.samples_per_s for key, t in trainers.items()}
    print(
        f"predictor training step ({INPUT_FRAMES}-frame windows, Adam), torch threads = 1, samples per CPU-second of "
        "the thread"
    )
    rows = []
    for kind in KINDS:
        for b in BATCHES:
            rows.append([describe(trainers[kind, b].model.config), b, sps[kind, b], sps[kind, b] / b])
    print_table(["model", "batch", "samples/s", "steps/s"], rows)
    small, large = BATCHES
    result = {"bench": "predictor"}
    # The Additive LSTM's figures keep their original keys; each other kind's are prefixed by its name.
    for kind in KINDS:
        prefix = "" if kind == "additive" else f"{kind}_"
        result[f"{prefix}batch1_sps"] = round(sps[kind, small], 1)
        result[f"{prefix}batched_sps"] = round(sps[kind, large], 1)
        result[f"{prefix}ratio"] = round(sps[kind, large] / sps[kind, small], 1)
    result.update({"batch": large, "threads": 1})
    print_result(result)
    return 0
