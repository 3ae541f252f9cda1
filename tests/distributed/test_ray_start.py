"""Starting Ray neither hangs nor joins what it was not told to (issue 23, items 5 and 7).

An unreachable cluster address is refused in one line after a bounded wait, a signal during that wait stops the
command at once, and neither leaves ``partial.json`` or ``run.lock`` behind. Without an address a command starts a
private runtime (``address="local"``), never the machine's ``ray start`` cluster.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time

import pytest
import ray
from under_test import start_physlearn, subprocess_env

import physlearn
from physlearn import ray_session as session
from physlearn.config_files import resolve_config_path
from physlearn.runs import LOCK_FILE, Stopped, graceful_stop


def _unused_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def _physlearn(tmp_path, *args, env_extra=None) -> subprocess.Popen:
    return start_physlearn(tmp_path, *args, env_extra=env_extra)


def test_an_unreachable_address_is_refused_after_a_bounded_wait_leaving_nothing(tmp_path):
    address = f"127.0.0.1:{_unused_port()}"
    out = tmp_path / "set"
    argv = ["data", "generate", "--config", str(resolve_config_path("data/test")), "--out", str(out)]
    argv += ["--set", "trials=2", "--set", "frames_per_trial=60", "--set", "workers=2", "--no-progress"]
    proc = _physlearn(tmp_path, *argv, env_extra={"RAY_ADDRESS": address, session.CONNECT_TIMEOUT_ENV: "2"})
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 2, err
    assert err.strip() == (
        f"physlearn data: error: RAY_ADDRESS {address}: no Ray cluster answers there (waited 2 s; "
        f"{session.CONNECT_TIMEOUT_ENV} changes it): start it, or give another address"
    )
    assert not out.exists()


def test_a_signal_while_waiting_for_a_cluster_stops_at_once_and_leaves_no_lock(tmp_path):
    run_dir = tmp_path / "catch"
    argv = ["agent", "pretrain-catch", "--no-progress", "--set", f"run_dir={run_dir}"]
    argv += ["--set", f"rollout.address=127.0.0.1:{_unused_port()}", "--set", "rollout.workers=1"]
    proc = _physlearn(tmp_path, *argv, env_extra={session.CONNECT_TIMEOUT_ENV: "600"})
    try:
        time.sleep(6.0)  # past the imports, into the wait (a signal earlier is a clean stop as well)
        assert proc.poll() is None, proc.stderr.read()
        proc.send_signal(signal.SIGTERM)
        started = time.time()
        _, err = proc.communicate(timeout=60)
        assert time.time() - started < 10
    finally:
        proc.kill()
    assert proc.returncode == 0, err
    assert "stopped: by SIGTERM" in err.strip().splitlines()[-1] and "Traceback" not in err
    assert not (run_dir / LOCK_FILE).exists()


def test_a_stop_requested_before_the_wait_begins_ends_it_at_once(monkeypatch):
    """The signal the test above sends can come before the wait (the imports and set-up took over 6 s at a load of 9):
    the job's flag is set then, and the wait must not outlast it (it ran its whole timeout)."""
    monkeypatch.setenv(session.CONNECT_TIMEOUT_ENV, "30")
    handlers = {sig: signal.getsignal(sig) for sig in session.STOP_SIGNALS}
    try:
        with graceful_stop() as stop:
            signal.raise_signal(signal.SIGTERM)  # the job's handler: the flag only
            assert stop.requested
            started = time.monotonic()
            with pytest.raises(Stopped, match="by SIGTERM while waiting for the Ray cluster"):
                session.wait_for_address(f"127.0.0.1:{_unused_port()}", "address")
            assert time.monotonic() - started < 5
    finally:
        for sig, handler in handlers.items():
            signal.signal(sig, handler)


def test_without_an_address_the_runtime_is_private(monkeypatch):
    """A ``ray start`` cluster on the machine is joined by a bare ``ray.init()``; physlearn asks for a local one."""
    calls = []
    monkeypatch.setattr(ray, "is_initialized", lambda: False)
    monkeypatch.setattr(ray, "init", lambda **kwargs: calls.append(kwargs))
    monkeypatch.setattr(session, "check_workers_import_this_physlearn", lambda: None)  # it needs the Ray not started
    for variable in ("RAY_ADDRESS", "RAY_JOB_ID"):
        monkeypatch.delenv(variable, raising=False)
    assert session.init_ray(num_cpus=3) == "local"
    assert calls[0]["address"] == "local" and calls[0]["num_cpus"] == 3
    assert "RAY_ADDRESS" not in os.environ


VANISHING_CWD = """
import os, shutil, sys, tempfile
import torch
from physlearn.jobs import survive_a_vanishing_working_dir
work = tempfile.mkdtemp()
os.chdir(work)
survive_a_vanishing_working_dir()  # what physlearn's entry point does first
shutil.rmtree(work)  # ray job submit unpacking the working dir again under the running driver
torch.optim.Adam(torch.nn.Linear(2, 2).parameters())  # torch's dynamo config read os.getcwd() here
print("optimizer built")
"""


def test_a_submitted_jobs_driver_survives_its_working_dir_vanishing(tmp_path):
    """The fresh two-node cluster's first job failed so (issue 23, item 17); a real process, a real vanished cwd."""
    from physlearn.jobs import SUBMITTED_JOB_ENV

    env = {**subprocess_env(), SUBMITTED_JOB_ENV: '{"runtime_env": {}, "metadata": {}}'}
    done = subprocess.run(
        [sys.executable, "-c", VANISHING_CWD], capture_output=True, text=True, env=env, cwd=tmp_path, timeout=300
    )
    assert done.returncode == 0 and done.stdout.strip() == "optimizer built", done.stderr[-2000:]


def test_workers_that_would_import_another_physlearn_are_refused_before_any_work(tmp_path):
    """``cd A && B/.venv/bin/physlearn ...``: Ray puts the working directory (A, with a physlearn/ of its own) first on
    the workers' path while the driver imports B's. The command stops in one line naming both, nothing written."""
    other = tmp_path / "other-checkout"
    (other / "physlearn").mkdir(parents=True)
    (other / "physlearn" / "__init__.py").write_text('MARKER = "another checkout"\n')
    script = tmp_path / "bin" / "physlearn"  # as the console script: its own folder on sys.path, not the working dir
    script.parent.mkdir()
    script.write_text("import sys\n\nfrom physlearn.cli.main import entry\n\nsys.exit(entry())\n")
    out = tmp_path / "set"
    argv = ["data", "generate", "--config", str(resolve_config_path("data/test")), "--out", str(out)]
    argv += ["--set", "trials=2", "--set", "frames_per_trial=60", "--set", "workers=2", "--no-progress"]
    proc = subprocess.run(
        [sys.executable, str(script), *argv],
        cwd=other,
        env=subprocess_env(),
        capture_output=True,
        text=True,
        timeout=180,
    )
    foreign, driver = (other / "physlearn" / "__init__.py").resolve(), os.path.realpath(physlearn.__file__)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.strip() == (
        f"physlearn data: error: {other.resolve()}: Ray's workers would import the physlearn here ({foreign}), not "
        f"this command's ({driver}): Ray puts the working directory first on the workers' path; run the command from "
        "another directory"
    )
    assert not out.exists()
