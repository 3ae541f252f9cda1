"""Interruption with real signals on real processes: SIGTERM and SIGINT write what the job has (a last
checkpoint, the finished shards) and exit 0 with a line saying so, in serial and Ray mode; kill -9 loses
at most the work since the last checkpoint or shard; re-running resumes and gives what an unbroken run gives."""

import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest
import torch
from _argv import TINY_TRAIN, set_args
from one_line import one_line_exit_2
from under_test import subprocess_env

from physlearn.config_files import CONFIG_DIR
from physlearn.data.generate import DataConfig, generate
from physlearn.data.shards import MANIFEST, PARTIAL
from physlearn.runs import load_checkpoint
from physlearn.training.pretrain_predictor import PretrainConfig, pretrain

#: The subprocesses import the physlearn these tests import (the checkout or an installed wheel), and run in a
#: directory of their own: every path they get is absolute, and they must not depend on the checkout.
ENV = subprocess_env()
WORKDIR = Path(tempfile.gettempdir())


def _physlearn(*args: str) -> list[str]:
    return [sys.executable, "-m", "physlearn", *args]


def _start(*args: str) -> subprocess.Popen:
    return subprocess.Popen(
        _physlearn(*args), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV, cwd=WORKDIR
    )


def _wait_for(condition, proc: subprocess.Popen, timeout: float = 180.0) -> None:
    deadline = time.time() + timeout
    while not condition():
        if proc.poll() is not None:
            raise AssertionError(f"process ended early ({proc.returncode}): {proc.stderr.read()[-2000:]}")
        if time.time() > deadline:
            proc.kill()
            raise AssertionError("timed out waiting for the process")
        time.sleep(0.1)


def _set_files(directory: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(directory.iterdir())}


def _shards_recorded(out: Path) -> int:
    try:
        return len(json.loads((out / PARTIAL).read_text())["shards"])
    except (OSError, ValueError, KeyError):
        return 0


TRAIN_CONFIG = "configs/data/train.yaml"
#: Enough shards that a set cannot finish between the first recorded shard and the signal (with 6, an idle machine
#: once generated them all first, and the run ended without a "stopped:" line).
N_TRIALS = 12
DATA = ["--set", f"trials={N_TRIALS}", "--set", "trials_per_shard=1", "--set", "frames_per_trial=905", "--no-progress"]


def _generate_args(out: Path, *extra: str) -> list[str]:
    """``data generate`` of the set ``DATA`` describes into ``out``, with ``extra`` arguments."""
    return ["data", "generate", "--config", TRAIN_CONFIG, "--out", str(out), *DATA, *extra]


def _run(*args: str, timeout: float | None = 300) -> subprocess.CompletedProcess:
    """``physlearn ARGS`` in a process of its own, to the end; its output captured as text."""
    return subprocess.run(_physlearn(*args), capture_output=True, text=True, env=ENV, cwd=WORKDIR, timeout=timeout)


@pytest.fixture(scope="module")
def unbroken_set(tmp_path_factory, generate_set):
    """The set ``DATA`` describes, generated serially in this process without a break."""
    out = tmp_path_factory.mktemp("unbroken") / "set"
    return _set_files(generate_set(CONFIG_DIR / "data" / "train.yaml", out, *DATA, "--set", "workers=0"))


#: (mode stopped in, signal, workers of the re-run): the set stopped under Ray by SIGINT is finished serially, which
#: also shows the bytes do not depend on the mode (and saves a Ray start; the SIGTERM case resumes under Ray).
STOPS = [("ray", signal.SIGTERM, "2"), ("ray", signal.SIGINT, "0"), ("serial", signal.SIGTERM, "0")]


@pytest.mark.parametrize("mode, sig, resume_workers", STOPS)
def test_data_generate_stops_on_a_signal_and_resumes_to_the_same_bytes(
    tmp_path, capsys, unbroken_set, mode, sig, resume_workers
):
    out = tmp_path / "set"
    workers = "2" if mode == "ray" else "0"
    proc = _start(*_generate_args(out, "--set", f"workers={workers}"))
    _wait_for(lambda: _shards_recorded(out) >= 1, proc)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err[-2000:]
    assert "stopped:" in err and "partial set" in err and "Traceback" not in err
    assert not (out / MANIFEST).exists() and 1 <= _shards_recorded(out) < N_TRIALS
    one_line_exit_2(["data", "inspect", out], capsys, "is a partial trial set")
    again = _run(*_generate_args(out, "--set", f"workers={resume_workers}"))
    assert again.returncode == 0, again.stderr[-2000:]
    assert _set_files(out) == unbroken_set


def test_data_generate_killed_with_sigkill_resumes_to_the_same_bytes(tmp_path, capsys, unbroken_set):
    out = tmp_path / "set"
    proc = _start(*_generate_args(out, "--set", "workers=0"))
    _wait_for(lambda: _shards_recorded(out) >= 2, proc)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    assert not (out / MANIFEST).exists()
    kept = {name: data for name, data in _set_files(out).items() if name.startswith("shard_")}
    again = _run(*_generate_args(out, "--set", "workers=0"))
    assert again.returncode == 0, again.stderr[-2000:]
    assert _set_files(out) == unbroken_set
    assert all(unbroken_set[name] == data for name, data in kept.items())
    one_line_exit_2(_generate_args(out), capsys, "already holds a complete trial set")


@pytest.fixture(scope="module")
def pretrain_sets(tmp_path_factory):
    root = tmp_path_factory.mktemp("pretrain_sets")
    for name, seed in (("train", 1), ("test", 2)):
        generate(
            DataConfig(name=name, trials=4, frames_per_trial=305, trials_per_shard=2, seed=seed, workers=0),
            root / name,
            progress=False,
        )
    return root


#: The pre-training run the signals stop: one epoch of 4,000 single-sample steps, so a signal 1 s in lands inside it.
PRETRAIN = {"epochs": 1, "batch_size": 1, "epoch_samples": 4000, "test_samples": 200, "checkpoint_steps": 0}


def _pretrain_args(root: Path, run: Path) -> list[str]:
    keys = {"run_dir": run, "train_data": root / "train", "test_data": root / "test", **PRETRAIN}
    return [arg for key, value in keys.items() for arg in ("--set", f"{key}={value}")]


@pytest.fixture(scope="module")
def straight_weights(tmp_path_factory, pretrain_sets) -> dict:
    """The weights an unbroken run of ``PRETRAIN`` ends with (run once here, for every signal)."""
    run_dir = tmp_path_factory.mktemp("straight")
    data = {"train_data": str(pretrain_sets / "train"), "test_data": str(pretrain_sets / "test")}
    pretrain(PretrainConfig(run_dir=str(run_dir), **data, **PRETRAIN), progress=False)
    return load_checkpoint(run_dir / "checkpoints" / "epoch_0001.pt")[0]["model"]


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_predictor_pretrain_stopped_in_its_first_epoch_checkpoints_and_resumes_exactly(
    tmp_path, pretrain_sets, straight_weights, sig
):
    run = tmp_path / "run"
    proc = _start("predictor", "pretrain", *_pretrain_args(pretrain_sets, run), "--no-progress")
    _wait_for(lambda: (run / "config.yaml").exists(), proc)  # written when training begins
    time.sleep(1.0)
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err[-2000:]
    assert out.startswith("stopped early: 0 epochs") and "checkpoint None" not in out
    assert "physlearn predictor: stopped: on a signal; checkpoint " in err.strip().splitlines()[-1]
    _, meta = load_checkpoint(run / "checkpoints" / "latest.pt")
    assert meta["epoch"] == 0 and 0 < meta["within_epoch"]["steps"] < PRETRAIN["epoch_samples"]
    resumed = _run("predictor", "pretrain", *_pretrain_args(pretrain_sets, run), "--resume", "--no-progress")
    assert resumed.returncode == 0, resumed.stderr[-2000:]
    broken, _ = load_checkpoint(run / "checkpoints" / "epoch_0001.pt")
    assert all(torch.equal(broken["model"][key], straight_weights[key]) for key in straight_weights)


# -- the loops' commands in Ray mode (their code is the training loop's; the mechanism is init_ray and the stop flag)


def _stopped_json(proc: subprocess.Popen, sig: int) -> dict:
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=180)
    assert proc.returncode == 0, err[-3000:]
    assert "SIGTERM received" not in err and "Traceback" not in err
    assert ": stopped: by SIGTERM; checkpoint " in err.strip().splitlines()[-1]  # issue 23, item 15
    result = json.loads(out.strip().splitlines()[-1])
    assert result["reason"] == "stopped"
    return result


def test_agent_pretrain_catch_on_ray_checkpoints_on_sigterm(tmp_path):
    run = tmp_path / "catch"
    proc = _start(
        "agent",
        "pretrain-catch",
        "--set",
        f"run_dir={run}",
        "--set",
        "max_minutes=5",
        "--set",
        "learn_start=200",
        "--set",
        "agent.batch_size=32",
        "--set",
        "rollout.worlds_per_worker=8",
        "--set",
        "log_every_s=1",
        "--no-progress",
    )
    _wait_for(lambda: (run / "metrics.jsonl").exists(), proc)  # Ray is up and the loop runs
    result = _stopped_json(proc, signal.SIGTERM)
    _, meta = load_checkpoint(run / "checkpoints" / "latest.pt")
    assert meta["counters"]["actions"] == result["actions"] > 0


def test_train_random_on_ray_checkpoints_on_sigterm(tmp_path, predictor_checkpoint):
    run = tmp_path / "random"
    settings = [f"run_dir={run}", f"predictor.checkpoint={predictor_checkpoint}", *TINY_TRAIN, "frames=100000000"]
    proc = _start("train", "random", *set_args(settings), "--no-progress")
    _wait_for(lambda: (run / "metrics.jsonl").exists(), proc)
    result = _stopped_json(proc, signal.SIGTERM)
    _, meta = load_checkpoint(run / "checkpoints" / "latest.pt")
    assert meta["counters"]["frames"] == result["frames"] > 0
