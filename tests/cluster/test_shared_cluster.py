"""The check that a test left the shared cluster as it found it sees a worker left running: a child of a node."""

import os
import signal
import subprocess
import sys
import time

from ray_nodes import LocalCluster

#: A stand-in for a raylet (its command line names the node's temp dir) that starts a "worker" and waits.
NODE = "import subprocess, sys, time; subprocess.Popen([sys.executable, '-c', 'import time; time.sleep(60)']); "
NODE += "time.sleep(60)"


def test_processes_names_the_nodes_and_their_children(tmp_path):
    cluster = LocalCluster(temp_dirs=[str(tmp_path / "rh")])
    node = subprocess.Popen([sys.executable, "-c", NODE, *cluster.temp_dirs])
    try:
        deadline = time.monotonic() + 30
        while len(cluster.processes()) < 2 and time.monotonic() < deadline:
            time.sleep(0.1)
        processes = cluster.processes()
        assert node.pid in processes and len(processes) == 2, processes
        assert cluster.pids() == [node.pid]  # the child's command line does not name the temp dir
    finally:
        for pid in cluster.processes():
            os.kill(pid, signal.SIGKILL)
        node.wait(timeout=30)
    assert not cluster.processes()
