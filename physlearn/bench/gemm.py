"""An RQN update's matrix products, counted, and the same products timed as plain GEMMs: ``bench rqn``'s efficiency.

An update (:meth:`~physlearn.agents.dqn.DQNLearner.update_from_batch`) is mostly oneDNN's LSTM, whose arithmetic is
matrix products: per call, the input projection of all frames at once and one recurrent product per frame, then the
head on the last hidden state. Counting those (2 m k n FLOPs a product of (m, k) by (k, n)) gives the update's FLOPs;
timing the same products as ``torch.mm`` on same-shape matrices in the same process gives what the CPU does on them
when nothing else is in the way. Their ratio, the update's FLOP/s over the GEMMs', is the share of the machine's GEMM
speed the update reaches: the rest of its time is the ops around the products (gates, gathers, the loss, Adam) and
each op's fixed cost.

Not counted: the gates' elementwise work, the loss and Adam (a few FLOPs an element, next to a product's
2 k an element). Counted as computed: :class:`~physlearn.agents.dqn.PairedQ`'s zero blocks, since its one LSTM of
twice the hidden size multiplies them.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import torch

from physlearn.agents.rqn import RQN_INPUT_SIZE
from physlearn.world.constants import FRAMES_PER_ACTION
from physlearn.world.cursor import N_ACTIONS

#: LSTM gates a hidden unit has (input, forget, cell, output): the products are 4 x hidden wide.
GATES = 4


@dataclass(frozen=True)
class Gemm:
    """``count`` products of an (m, k) by a (k, n) matrix."""

    m: int
    k: int
    n: int
    count: int = 1

    @property
    def flops(self) -> int:
        return 2 * self.m * self.k * self.n * self.count


def rqn_forward_gemms(batch: int, hidden: int, actions: int = N_ACTIONS) -> list[Gemm]:
    """One RQN forward pass on ``batch`` states: the LSTM's input projection over every frame, one recurrent product
    a frame (the first one too: oneDNN multiplies the zero initial state), and the head on the last hidden state."""
    frames = FRAMES_PER_ACTION
    return [
        Gemm(batch * frames, RQN_INPUT_SIZE, GATES * hidden),
        Gemm(batch, hidden, GATES * hidden, count=frames),
        Gemm(batch, hidden, actions),
    ]


def backward_gemms(forward: list[Gemm]) -> list[Gemm]:
    """The backward pass of ``forward``'s products: for each, the gradient of its left factor (m, n) x (n, k) and of
    its right one (k, m) x (m, n), twice its FLOPs (oneDNN's LSTM computes the input's gradient too)."""
    return [g for f in forward for g in (Gemm(f.m, f.n, f.k, f.count), Gemm(f.k, f.m, f.n, f.count))]


def rqn_update_gemms(batch: int, hidden: int, double: bool = True) -> list[Gemm]:
    """One DQN update's products: the next states' no-grad pass (Double DQN: :class:`~physlearn.agents.dqn.PairedQ`,
    one RQN of hidden ``2 hidden`` and ``2 x 6`` outputs; else the target alone), then the online network's forward
    and backward passes on the states."""
    next_pass = rqn_forward_gemms(batch, 2 * hidden, 2 * N_ACTIONS) if double else rqn_forward_gemms(batch, hidden)
    online = rqn_forward_gemms(batch, hidden)
    return next_pass + online + backward_gemms(online)


def flops(gemms: list[Gemm]) -> int:
    return sum(g.flops for g in gemms)


class TimedGemms:
    """The products of ``gemms`` as ``torch.mm`` into preallocated outputs; ``run`` does them for a time in rounds.

    Time is the calling thread's CPU time, like ``bench rqn``'s updates, which it alternates with.
    """

    def __init__(self, gemms: list[Gemm], seed: int = 0):
        generator = torch.Generator().manual_seed(seed)
        self.gemms = gemms
        self.operands = [
            (torch.randn(g.m, g.k, generator=generator), torch.randn(g.k, g.n, generator=generator)) for g in gemms
        ]
        self.outputs = [torch.empty(g.m, g.n) for g in gemms]
        self.rounds, self.seconds = 0, 0.0
        self._once()  # warm-up, not counted

    def _once(self) -> None:
        for gemm, (a, b), out in zip(self.gemms, self.operands, self.outputs):
            for _ in range(gemm.count):
                torch.mm(a, b, out=out)

    def run(self, seconds: float) -> None:
        start = time.thread_time()
        while time.thread_time() - start < seconds:
            self._once()
            self.rounds += 1
        self.seconds += time.thread_time() - start

    @property
    def flops_per_s(self) -> float:
        return self.rounds * flops(self.gemms) / self.seconds
