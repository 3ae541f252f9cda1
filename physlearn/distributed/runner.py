"""Runners that drive rollout workers for a learner: serially in one process, or as Ray actors.

Both expose the same two calls, so the training loop does not know which it has:

- ``submit(worker, n_actions, epsilon, version, handle)`` asks a worker for a chunk;
- ``collect()`` returns a finished :class:`~physlearn.distributed.workers.Chunk` (blocking until
  one is ready), with ``worker`` set.

The Ray runner keeps one request in flight per worker, so workers simulate while the learner
updates. Workers are created with ``max_restarts`` (Ray restarts a dead actor, running its
constructor again); a request that fails because its worker died is counted in ``restarts``
and sent again, and the restarted worker, holding no weights, pulls the current version with
that request. Nothing of the learner lives in a worker, so its state is untouched.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import ray
import torch
from ray.exceptions import RayActorError

from physlearn.config import option
from physlearn.distributed.workers import Chunk, RolloutWorker, WorkerSpec


@dataclass
class WorkerPoolConfig:
    """The rollout workers a trainer drives (catch and active-learning configs extend it)."""

    workers: int = option(1, "rollout workers (Ray actors, 1 CPU each)", min=1, max=1024)
    worlds_per_worker: int = option(64, "batched worlds per worker", min=1, max=4096)
    chunk_actions: int = option(32, "actions of every world per worker call", min=1, max=10000)
    max_restarts: int = option(-1, "Ray restarts of a dead worker (-1: unlimited)", min=-1)
    num_cpus: int = option(2, "CPUs of the local Ray runtime (ignored when joining a cluster)", min=1)
    address: str = option("", "Ray address to join ('' = local runtime, or the cluster under ray job submit)")


class SerialRunner:
    """The workers as plain objects in this process; chunks come back in request order."""

    mode = "serial"

    def __init__(self, n_workers: int, spec: WorkerSpec):
        # A worker gives its process 1 torch thread; in this (the learner's) process the learner's setting stands.
        learner_threads = torch.get_num_threads()
        self.workers = [RolloutWorker(i, spec) for i in range(n_workers)]
        torch.set_num_threads(learner_threads)
        self._queue: deque = deque()
        self.restarts = 0

    def submit(self, worker: int, n_actions: int, epsilon: float, version: int, handle) -> None:
        self._queue.append((worker, (n_actions, epsilon, version, handle)))

    def collect(self) -> Chunk:
        worker, args = self._queue.popleft()
        return self.workers[worker].sample(*args)

    def pending(self) -> int:
        return len(self._queue)

    def shutdown(self) -> None:
        self.workers = []


class RayRunner:
    """Workers as Ray actors (1 CPU each), restarted by Ray if they die."""

    mode = "ray"

    def __init__(self, n_workers: int, spec: WorkerSpec, max_restarts: int = -1, latest=None):
        #: () -> (version, handle) of the current weights, used when a request is retried
        self.latest = latest
        remote = ray.remote(num_cpus=1, max_restarts=max_restarts)(RolloutWorker)
        self.workers = [remote.remote(i, spec) for i in range(n_workers)]
        self._pending: dict = {}
        self.restarts = 0

    def submit(self, worker: int, n_actions: int, epsilon: float, version: int, handle) -> None:
        args = (n_actions, epsilon, version, handle)
        ref = self.workers[worker].sample.remote(*args)
        self._pending[ref] = (worker, args)

    def collect(self) -> Chunk:
        while True:
            ready, _ = ray.wait(list(self._pending), num_returns=1)
            ref = ready[0]
            worker, args = self._pending.pop(ref)
            try:
                return ray.get(ref)
            except RayActorError:
                # The worker died and Ray restarts it: ask again, with the current weights.
                self.restarts += 1
                if self.latest is not None:
                    args = (args[0], args[1], *self.latest())
                self._pending[self.workers[worker].sample.remote(*args)] = (worker, args)

    def pending(self) -> int:
        return len(self._pending)

    def shutdown(self) -> None:
        for w in self.workers:
            ray.kill(w)
        self.workers = []
