"""Signals end every command cleanly, with real signals on real processes (issue 23, items 4 and 15).

``observe`` writes the trials it finished and ``agent evaluate-catch`` stops between actions: one ``stopped:`` line,
exit 0 (they exited 130 and 143 with nothing written). A signal from the process's first moment (during the imports,
before any job loop listens) is a clean stop too, not the shell's 143.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest
from under_test import start_physlearn, subprocess_env

from physlearn.agents.rqn import RQNActor
from physlearn.data.generate import DataConfig, generate
from physlearn.runs import StopSignal, save_checkpoint, stop_at_once

ENV = subprocess_env()


def _start(tmp_path: Path, *args: str) -> subprocess.Popen:
    return start_physlearn(tmp_path, *args)


def _catches(pid: int, sig: signal.Signals) -> bool:
    """Whether process ``pid`` has a handler for ``sig`` (Linux: the SigCgt mask of /proc/PID/status)."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    mask = int(next(line for line in status.splitlines() if line.startswith("SigCgt:")).split()[1], 16)
    return bool(mask & (1 << (sig - 1)))


def _wait_for(condition, proc: subprocess.Popen, timeout: float = 120.0) -> None:
    deadline = time.time() + timeout
    while not condition():
        assert proc.poll() is None, f"ended early ({proc.returncode}): {proc.stderr.read()[-2000:]}"
        assert time.time() < deadline, "timed out"
        time.sleep(0.02)


def _ends_stopped(proc: subprocess.Popen, command: str) -> tuple[str, str]:
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err[-2000:]
    last = err.strip().splitlines()[-1]
    assert last.startswith(f"physlearn {command}: stopped: by SIG") or last.startswith("physlearn: stopped: by SIG")
    assert "Traceback" not in err and "Exception ignored" not in err
    return out, err


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_observe_stopped_writes_the_trials_it_finished(tmp_path, sig):
    generate(
        DataConfig(trials=3, frames_per_trial=150, trials_per_shard=3, workers=0), tmp_path / "set", progress=False
    )
    out = tmp_path / "posterior.json"
    proc = _start(tmp_path, "observe", str(tmp_path / "set"), "--out", str(out))
    try:
        first = proc.stdout.readline()  # "trial 0: MAP ..." once the first trial is judged
        assert first.startswith("trial 0:"), proc.stderr.read()[-2000:]
        proc.send_signal(sig)
        stdout, err = _ends_stopped(proc, "observe")
    finally:
        proc.kill()
    assert f"after 1 of 3 trials; {out} holds them" in err or "after 2 of 3 trials" in err
    document = json.loads(out.read_text())
    assert document["stopped"] is True and 1 <= len(document["trials"]) < 3
    assert json.loads(stdout.strip().splitlines()[-1])["trials"] == len(document["trials"])


def test_evaluate_catch_stops_where_it_is(tmp_path):
    actor = RQNActor(hidden=8)
    checkpoint = save_checkpoint(tmp_path / "agent", {"network": actor.network.state_dict()}, {"hidden": 8, "step": 0})
    proc = _start(tmp_path, "agent", "evaluate-catch", str(checkpoint), "--episodes", "100000", "--max-actions", "500")
    try:
        time.sleep(8.0)  # well into the episodes (the imports and the first batch take a few seconds)
        assert proc.poll() is None, proc.stderr.read()[-2000:]
        proc.send_signal(signal.SIGTERM)
        started = time.time()
        _ends_stopped(proc, "agent")
        assert time.time() - started < 10
    finally:
        proc.kill()


def test_a_signal_during_the_imports_is_a_clean_stop(tmp_path):
    spec = {"setup": [3, 0, -3, 0, 0, 3, "A"], "start": {"pos": [[1, 1], [2, 2], [3, 3], [4, 1]]}, "actions": [1] * 50}
    (tmp_path / "spec.json").write_text(json.dumps(spec))
    proc = _start(tmp_path, "simulate", str(tmp_path / "spec.json"), "--out", str(tmp_path / "frames.npy"))
    try:
        _wait_for(lambda: _catches(proc.pid, signal.SIGTERM), proc, timeout=60)
        proc.send_signal(signal.SIGTERM)
        _ends_stopped(proc, "simulate")
    finally:
        proc.kill()
    assert not (tmp_path / "frames.npy").exists()


def test_two_sigints_20_ms_apart_keep_the_checkpoint_and_end_without_a_traceback(tmp_path):
    from physlearn.runs import load_checkpoint

    for name, seed in (("train", 1), ("test", 2)):
        generate(DataConfig(trials=2, seed=seed, frames_per_trial=300, workers=0), tmp_path / name, progress=False)
    run = tmp_path / "run"
    settings = [f"train_data={tmp_path / 'train'}", f"test_data={tmp_path / 'test'}", f"run_dir={run}"]
    # 200 epochs, so the signals come while it trains: on an idle machine one epoch here ends within the 1 s wait
    settings += ["batch_size=1", "epochs=200", "test_samples=50", "checkpoint_steps=0", "model.hidden=8"]
    proc = _start(tmp_path, "predictor", "pretrain", "--no-progress", *[w for s in settings for w in ("--set", s)])
    try:
        _wait_for(lambda: (run / "config.yaml").exists(), proc)  # written when training begins
        time.sleep(1.0)
        proc.send_signal(signal.SIGINT)
        time.sleep(0.02)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=120)
    finally:
        proc.kill()
    # 0: the second signal came before the save ended and waited for it; 130: after, while main still ran; -SIGINT
    # (a shell's 130 too): after main returned, once CPython's finalisation had put the default handler back
    assert proc.returncode in (0, 130, -signal.SIGINT), err[-2000:]
    assert "Traceback" not in err and "Exception ignored" not in err, err[-2000:]
    last = err.strip().splitlines()[-1]
    assert last == "physlearn predictor: interrupted" or last.startswith("physlearn predictor: stopped: ")
    latest = run / "checkpoints" / "latest.pt"
    if last.startswith("physlearn predictor: stopped: ") or latest.exists():
        load_checkpoint(latest)  # the stop's checkpoint, whole (a second signal during the save waited for it)
    # else the second signal came before the stop's save began: Ctrl-C twice aborts then, leaving no partial file
    assert not list((run / "checkpoints").glob(".*")), "a temporary checkpoint file was left behind"


def test_a_stop_signal_is_not_caught_by_a_librarys_except_exception():
    """A signal handler raises inside whatever runs; numpy's norm wraps int(axis) in ``except Exception`` and made
    the stop a TypeError (seen in CI: evaluate-catch ended in a traceback instead of one ``stopped:`` line)."""
    caught = []
    with pytest.raises(StopSignal, match="by SIGTERM"):
        with stop_at_once():
            try:
                os.kill(os.getpid(), signal.SIGTERM)
                time.sleep(5.0)  # the handler runs here, inside the try
            except Exception as exc:
                caught.append(exc)
    assert caught == []
