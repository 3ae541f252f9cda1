"""`ray job submit` as cluster/README.md does it: the working dir is uploaded, the entrypoint is
``python -m physlearn`` with a config named by its packaged name, and the run directory is an absolute path under
the storage path (the manifests' mounted volume), outside the job's working dir, which Ray deletes with the session.
(`ray job submit -- ARGS` shell-quotes each argument, so a ``$VAR`` in ARGS is never expanded: give the path.)"""

from __future__ import annotations

import json
import re
import time
from pathlib import Path

import pytest
from ray_nodes import ray_cli
from under_test import needs_checkout

#: What cluster/README.md leaves out of the upload (gitignore syntax: "/data" is the top-level data/, "data" would
#: also drop the package physlearn/data).
EXCLUDES = ["/.venv", "/runs", "/data", "/checkpoints", "/build", "/dist", ".git", "*.pt", "*.mp4"]


@pytest.mark.ray_cluster
@needs_checkout  # uploads the checkout as the working dir
def test_ray_job_submit_pretrain_catch(local_cluster, tmp_path):
    local_cluster.start_head(num_cpus=2)
    storage = tmp_path / "storage"  # the mounted volume of the manifests
    runtime_env = json.dumps({"excludes": EXCLUDES})
    tiny = ["total_actions=2000", "learn_start=200", "agent.batch_size=32", "rollout.worlds_per_worker=8"]
    tiny += ["rollout.chunk_actions=25", "max_minutes=0", f"run_dir={storage}/runs/catch"]
    entrypoint = ["python", "-m", "physlearn", "agent", "pretrain-catch", "--config", "catch"]
    entrypoint += [a for t in tiny for a in ("--set", t)]
    address = local_cluster.dashboard_address
    for _ in range(10):  # the head's job agent may need a few seconds after `ray start`
        submit = ray_cli(
            "job", "submit", "--address", address, "--working-dir", ".", "--runtime-env-json", runtime_env, "--",
            *entrypoint, env=local_cluster.env, timeout=150,
        )  # fmt: skip
        if "No available agent" not in submit.stderr:
            break
        time.sleep(2)
    assert submit.returncode == 0, (submit.stdout[-3000:], submit.stderr[-3000:])
    job_id = re.search(r"raysubmit_\w+", submit.stdout + submit.stderr).group(0)
    status = ray_cli("job", "status", "--address", address, job_id, env=local_cluster.env)
    assert f"Job '{job_id}' succeeded" in status.stdout + status.stderr, status.stdout + status.stderr
    assert '"reason": "budget"' in submit.stdout
    run_dir = Path(storage) / "runs" / "catch"
    assert (run_dir / "checkpoints" / "latest.pt").exists() and (run_dir / "config.yaml").exists()
