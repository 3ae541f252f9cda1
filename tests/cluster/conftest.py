"""The cluster tests start and stop Ray nodes of their own; they run after every other test so that their
start-up (which briefly loads both cores) does not slow the timed tests.

Starting a head and a node takes 20-35 s on the loaded 2-core machine, so the tests that need the recipes' shape
(a head with no CPUs for tasks and one node with 2) share one such cluster, started when the first of them runs and
stopped (by pid) at the end of the session. Each test must leave it as it found it: the same node processes and
raylet children (no worker of its job left running, no node down) and nothing in the node's working directory;
one that does not gets a warning in the test summary, and the next test gets a new cluster. A warning, not a
failure: Ray may keep an idle worker ready after a job, which is not a fault of the test; what each test asserts
is in the test.
"""

from __future__ import annotations

import shutil
import time
import warnings

import pytest
from ray_nodes import BIN, LocalCluster

#: How long a finished job's workers may take to exit before the cluster counts as changed (and is replaced).
SETTLE_SECONDS = 20


def pytest_collection_modifyitems(session, config, items):
    last = [item for item in items if item.get_closest_marker("ray_cluster")]
    rest = [item for item in items if not item.get_closest_marker("ray_cluster")]
    # the tests that need a cluster no job has run on go first, so they can have the shared one (stable sort)
    last.sort(key=lambda item: "fresh_two_nodes" not in getattr(item, "fixturenames", ()))
    items[:] = rest + last


def pytest_configure(config):
    config.addinivalue_line("markers", "ray_cluster: starts its own Ray nodes; runs last")


class SharedCluster:
    """The one two-node cluster of the session, started on first use; ``used`` says whether any test had it."""

    def __init__(self, node_dir_factory) -> None:
        self._node_dir_factory = node_dir_factory
        self.cluster: LocalCluster | None = None
        self.used = False

    def get(self) -> LocalCluster:
        if self.cluster is None:
            cluster = LocalCluster()
            self.cluster, self.used = cluster, False
            cluster.start_head(num_cpus=0)
            cluster.add_node(num_cpus=2, cwd=self._node_dir_factory())
        return self.cluster

    def discard(self) -> None:
        if self.cluster is not None:
            cluster, self.cluster = self.cluster, None
            cluster.stop()
            assert not cluster.pids(), "Ray node processes left running"


@pytest.fixture(scope="session")
def _shared_cluster(tmp_path_factory):
    if shutil.which("ray", path=str(BIN)) is None:
        pytest.skip("ray CLI not installed")
    shared = SharedCluster(lambda: tmp_path_factory.mktemp("node_cwd"))
    try:
        yield shared
    finally:
        shared.discard()


def _lend(shared: SharedCluster):
    """Lend the shared cluster to one test; afterwards check it is as the test found it (else replace it)."""
    try:
        cluster = shared.get()
    except BaseException:
        shared.discard()  # a half-started cluster: stop what did start
        raise
    shared.used = True
    node_dir = cluster.node_dirs[0]
    before = cluster.processes()
    yield cluster
    deadline = time.monotonic() + SETTLE_SECONDS
    while cluster.processes() != before and time.monotonic() < deadline:
        time.sleep(0.5)
    left = cluster.processes() ^ before
    written = sorted(node_dir.iterdir())
    if left or written:
        shared.discard()
        warnings.warn(
            f"the shared cluster changed in this test (processes {sorted(left)} started or ended, node directory "
            f"written: {[p.name for p in written]}); the next test gets a new one",
            stacklevel=1,
        )


@pytest.fixture
def two_nodes(_shared_cluster):
    """A :class:`LocalCluster` of a head with no CPUs for tasks and a node with 2 (``node_dirs[0]`` its working
    directory), shared with the other tests that ask for it; other jobs may have run on it."""
    yield from _lend(_shared_cluster)


@pytest.fixture
def fresh_two_nodes(_shared_cluster):
    """:func:`two_nodes` on which no job has run yet: the shared one if no test had it, else a new one."""
    if _shared_cluster.used:
        _shared_cluster.discard()
    yield from _lend(_shared_cluster)
