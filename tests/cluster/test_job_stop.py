"""`ray job stop` against the cluster tests' shared local cluster (the shard tasks run on its second node): the job's
driver gets SIGTERM, saves what it has (here: the shards of a trial set finished so far) and exits 0 before Ray's
grace period ends; re-running the command finishes the set.
"""

import json
import re
import subprocess
import sys
import time

import pytest
from ray_nodes import ray_cli
from test_job_submit import EXCLUDES
from under_test import needs_checkout, subprocess_env


@pytest.mark.ray_cluster
@needs_checkout  # uploads the checkout as the working dir
def test_ray_job_stop_leaves_a_resumable_data_set(two_nodes, tmp_path):
    address, env = two_nodes.dashboard_address, two_nodes.env
    out = tmp_path / "set"
    command = ["physlearn", "data", "generate", "--config", "data/train", "--out", str(out), "--set", "trials=40"]
    command += ["--set", "trials_per_shard=1", "--set", "frames_per_trial=905", "--set", "workers=1", "--no-progress"]
    runtime_env = json.dumps({"excludes": EXCLUDES, "env_vars": {"RAY_JOB_STOP_WAIT_TIME_S": "30"}})
    for _ in range(10):  # the head's job agent may need a few seconds after `ray start`
        submitted = ray_cli(
            "job", "submit", "--address", address, "--working-dir", ".", "--runtime-env-json", runtime_env,
            "--no-wait", "--", "python", "-m", *command, env=env, timeout=150,
        )  # fmt: skip
        if "No available agent" not in submitted.stderr:
            break
        time.sleep(2)
    assert submitted.returncode == 0, submitted.stderr[-3000:]
    job_id = re.search(r"raysubmit_\w+", submitted.stdout + submitted.stderr).group(0)
    deadline = time.time() + 240
    while not (out / "partial.json").exists() or not json.loads((out / "partial.json").read_text())["shards"]:
        assert time.time() < deadline, ray_cli("job", "logs", "--address", address, job_id, env=env).stdout[-3000:]
        time.sleep(0.5)
    stopped = ray_cli("job", "stop", "--address", address, job_id, timeout=120, env=env)
    assert stopped.returncode == 0, stopped.stderr[-2000:]
    logs = ray_cli("job", "logs", "--address", address, job_id, timeout=60, env=env).stdout
    assert "stopped:" in logs and "partial set" in logs and "SIGTERM received" not in logs, logs[-3000:]
    assert not (out / "manifest.json").exists()
    rerun = [sys.executable, "-m", *command, "--set", "workers=0"]
    finished = subprocess.run(rerun, capture_output=True, text=True, cwd=tmp_path, env=subprocess_env(), timeout=600)
    assert finished.returncode == 0, finished.stderr[-2000:]
    assert (out / "manifest.json").exists() and not (out / "partial.json").exists()
