"""``physlearn bench rollout``: env frames/s through Ray rollout workers with batched policy inference.

One worker against two, side by side in one run. Each worker runs 64 batched worlds and an RQN
copy (one forward pass for all its worlds per action) and returns chunks of 32 actions; the
driver keeps one request in flight per worker and only collects (no learner), so the figure is
the rollout side's ceiling. On a 2-core machine two workers can at best double one.
"""

from __future__ import annotations

import time

from physlearn.agents.config import AgentConfig
from physlearn.agents.dqn import DQNLearner
from physlearn.bench import print_result, print_table
from physlearn.distributed.params import ParameterStore
from physlearn.distributed.runner import RayRunner
from physlearn.distributed.workers import WorkerSpec
from physlearn.ray_session import init_ray

WORLDS = 64
CHUNK = 32


def _measure(n_workers: int, seconds: float, seed: int) -> dict:
    store = ParameterStore(use_ray=True)
    store.publish(DQNLearner(AgentConfig(hidden=22), seed=seed).get_weights())
    runner = RayRunner(n_workers, WorkerSpec(n_worlds=WORLDS, seed=seed, hidden=22))
    for w in range(n_workers):  # warm up: build worlds, pull weights
        runner.submit(w, 2, 0.1, *store.latest())
    for _ in range(n_workers):
        runner.collect()
    for w in range(n_workers):
        runner.submit(w, CHUNK, 0.1, *store.latest())
    frames = chunks = 0
    began = time.perf_counter()
    while time.perf_counter() - began < seconds:
        chunk = runner.collect()
        frames += chunk.env_frames
        chunks += 1
        runner.submit(chunk.worker, CHUNK, 0.1, *store.latest())
    elapsed = time.perf_counter() - began
    runner.shutdown()
    return {"workers": n_workers, "frames_per_s": frames / elapsed, "chunks": chunks, "seconds": elapsed}


def run(args) -> int:
    seconds = args.seconds if args.seconds is not None else 10.0
    init_ray(num_cpus=2)
    one = _measure(1, seconds, args.seed)
    two = _measure(2, seconds, args.seed)
    print_table(
        ["workers", "env frames/s", "chunks", "seconds"],
        [[r["workers"], r["frames_per_s"], r["chunks"], r["seconds"]] for r in (one, two)],
    )
    print_result(
        {
            "bench": "rollout",
            "worlds_per_worker": WORLDS,
            "chunk_actions": CHUNK,
            "one_worker_frames_per_s": round(one["frames_per_s"], 1),
            "two_workers_frames_per_s": round(two["frames_per_s"], 1),
            "ratio": round(two["frames_per_s"] / one["frames_per_s"], 3),
        }
    )
    return 0
