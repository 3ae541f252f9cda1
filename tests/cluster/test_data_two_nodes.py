"""Data generation across nodes: a head that offers no CPUs (as the manifests' head, `num-cpus: 0`) and a second
node that does, both on this machine with their own `ray start`. The driver joins the cluster (RAY_ADDRESS), its
shard tasks can only run on the second node, and their results (returned as bytes) are written by the driver."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from under_test import subprocess_env


def _worker_logs(temp_dir: str) -> list[Path]:
    """Log files of the Python workers a node started (``worker-<id>-<job>-<pid>.out``: a job's own workers)."""
    return list(Path(temp_dir).glob("session_*/logs/worker-*.out"))


@pytest.mark.ray_cluster
def test_data_generate_runs_its_tasks_on_the_second_node(two_nodes, tmp_path):
    head_temp, node_temp = two_nodes.temp_dirs
    # the cluster is shared: what counts is what this test's job started (each job starts workers of its own)
    head_before, node_before = set(_worker_logs(head_temp)), set(_worker_logs(node_temp))
    out = tmp_path / "driver" / "train"
    env = subprocess_env({**two_nodes.env, "RAY_ADDRESS": two_nodes.gcs_address})
    tiny = ["trials=4", "frames_per_trial=60", "trials_per_shard=2", "workers=2"]
    args = [sys.executable, "-m", "physlearn", "data", "generate", "--config", "data/train", "--out", str(out)]
    args += ["--no-progress", *[a for t in tiny for a in ("--set", t)]]
    done = subprocess.run(args, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=240)
    assert done.returncode == 0, (done.stdout[-2000:], done.stderr[-3000:])

    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["trials"] == 4 and len(manifest["shards"]) == 2
    shards = sorted(out.glob("shard_*.npz"))
    assert len(shards) == 2
    for shard in shards:
        with np.load(shard) as data:
            assert data["frames"].shape == (2, 60, 22) and np.isfinite(data["frames"]).all()
    # the tasks ran on the second node: it started Python workers, the CPU-less head started none
    assert set(_worker_logs(node_temp)) - node_before and not set(_worker_logs(head_temp)) - head_before
