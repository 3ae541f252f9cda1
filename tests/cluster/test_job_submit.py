"""`ray job submit` as README.md's "Running on a cluster" does it, against a local head: the checkout is uploaded as
the working dir, the entrypoint is ``physlearn run`` (the main job: predictor and catch pre-training, the held-out
world learned by each method, the report) at a tiny scale via ``--set``, and the run directory is an absolute path
under the storage path (the manifests' mounted volume), outside the job's working dir, which Ray deletes with the
session. report.md, summary.json and curves.jsonl must land there, with the catch agent's checkpoint, and nothing in
the working dir. (`ray job submit -- ARGS` shell-quotes each argument, so a ``$VAR`` in ARGS is never expanded:
give the path.) About 1.5-3 min on the loaded 2-core machine; it also stands for the README's catch pre-training
job, which is this job's catch stage."""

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
#: The main job at a tiny scale, on the Ray actor-learner (not serial): one world, one seed, two methods.
TINY = [
    "worlds=1",
    "seeds=1",
    "methods=[concurrent, random]",
    "parallel_units=1",
    "video_actions=0",
    "pretrain.train_trials=4",
    "pretrain.test_trials=2",
    "pretrain.frames_per_trial=200",
    "pretrain.epochs=1",
    "pretrain.epoch_samples=256",
    "pretrain.batch_size=64",
    "pretrain.hidden=8",
    "pretrain.catch_actions=400",
    "pretrain.catch_minutes=0",
    "pretrain.catch_worlds=4",
    "active.frames=600",
    "active.eval_every=600",
    "active.test_trials=1",
    "active.test_samples=200",
    "active.test_rollouts=8",
    "active.learn_start=50",
    "active.agent.batch_size=32",
    "active.predictor.batch_size=64",
    "active.rollout.worlds_per_worker=4",
    "active.rollout.chunk_actions=4",
    "active.knowledge.hypotheses=16",  # the observer weighs 16 setups, not all 3,645
]


#: Seconds one ``ray job submit`` may take: the tiny run took 260 s beside other work (wave 12) and timed out at 400 s
#: twice when the suite ran beside a judge run on the 2 cores (waves 12 and 13); the test asserts what the job leaves,
#: not its speed.
SUBMIT_SECONDS = 600


def submit(address: str, entrypoint: list[str], env: dict[str, str]):
    """``ray job submit --working-dir .`` with the README's excludes; retried while the head's job agent starts."""
    runtime_env = json.dumps({"excludes": EXCLUDES})
    for _ in range(10):
        done = ray_cli(
            "job", "submit", "--address", address, "--working-dir", ".", "--runtime-env-json", runtime_env, "--",
            *entrypoint, env=env, timeout=SUBMIT_SECONDS,
        )  # fmt: skip
        if "No available agent" not in done.stderr:
            return done
        time.sleep(2)
    return done


@pytest.mark.ray_cluster
@needs_checkout  # uploads the checkout as the working dir
def test_ray_job_submit_physlearn_run_leaves_the_report_on_the_storage_path(fresh_two_nodes, tmp_path):
    # The job is the first on a fresh two-node cluster, as the recipes' clusters are: a head with no CPUs for tasks
    # (the driver runs there) and a node that joins it. Ray unpacks the working dir again when that node's first
    # worker starts, under the running driver, whose current directory then vanishes (issue 23, item 17: torch
    # asked for it when the first optimiser was built and the job failed on every fresh cluster).
    cluster = fresh_two_nodes
    run_dir = tmp_path / "storage" / "runs" / "main"  # STORAGE: the recipes' mounted volume
    entrypoint = ["physlearn", "run", "--no-progress"]
    entrypoint += [a for t in [*TINY, f"run_dir={run_dir}"] for a in ("--set", t)]
    done = submit(cluster.dashboard_address, entrypoint, cluster.env)
    assert done.returncode == 0, (done.stdout[-3000:], done.stderr[-3000:])
    job_id = re.search(r"raysubmit_\w+", done.stdout + done.stderr).group(0)
    status = ray_cli(
        "job", "status", "--address", cluster.dashboard_address, job_id, env=cluster.env, timeout=180
    )  # the CLI alone took over 60 s at a load of 100 on the 2 cores
    assert f"Job '{job_id}' succeeded" in status.stdout + status.stderr, status.stdout + status.stderr
    assert f"report: {run_dir / 'report.md'}" in done.stdout and "warning: run directory" not in done.stdout
    assert f"tensorboard --logdir {run_dir}" in done.stdout

    report = (run_dir / "report.md").read_text()
    assert "| concurrent |" in report and "| random |" in report
    summary = json.loads((run_dir / "summary.json").read_text())
    assert set(summary["units"]) == {"concurrent", "random"}
    curves = [json.loads(line) for line in (run_dir / "curves.jsonl").read_text().splitlines()]
    assert {c["method"] for c in curves} == {"concurrent", "random"}
    catch = run_dir / "pretrain" / "catch"
    assert (catch / "checkpoints" / "latest.pt").exists() and (catch / "config.yaml").exists()
    assert json.loads((catch / "done.json").read_text())["actions"] >= 400  # the catch budget, spent
    # Every relative path would have landed in the job's working dir on the head, which Ray deletes: none did.
    working_dirs = [p for temp in cluster.temp_dirs for p in Path(temp).glob("session_*/runtime_resources/*")]
    assert working_dirs, "the head kept no runtime resources: the check below would pass vacuously"
    # (the uploaded package has a module folder physlearn/runs/ of its own: not a run's output)
    stray = [
        p
        for w in working_dirs
        for p in w.rglob("*")
        if p.name in ("runs", "report.md", "summary.json") and "physlearn" not in p.relative_to(w).parts
    ]
    assert not stray, stray
