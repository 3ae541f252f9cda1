"""A signal stops the whole comparison: no later stage runs, no stage is marked done early, a re-run resumes.

Real signals on a real ``physlearn experiment compare`` subprocess (``physlearn run`` is the same job on another
config), in serial mode and in Ray mode, where ``ray.init`` must not take the job's SIGTERM handler.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

from _argv import TINY_UNIT, set_args
from under_test import subprocess_env

from physlearn.cli.main import EXIT_STOPPED

TINY = [
    "serial=true",
    "parallel_units=1",
    "worlds=1",
    "seeds=1",
    "methods=[concurrent, random]",
    "video_actions=0",
    "pretrain.train_trials=4",
    "pretrain.test_trials=2",
    "pretrain.frames_per_trial=200",
    "pretrain.epoch_samples=256",
    "pretrain.batch_size=64",
    "pretrain.hidden=8",
    "pretrain.catch_minutes=2.0",
    "pretrain.catch_worlds=4",
    # compare defaults to configs/compare.yaml: back to the small predictor and no knowledge evaluation
    "pretrain.kind=additive",
    "pretrain.epochs=4",
    "active.knowledge.hypotheses=0",
    *TINY_UNIT,
]


def start(run_dir: Path, *overrides: str) -> tuple[subprocess.Popen, Path]:
    args = set_args([f"run_dir={run_dir}", *TINY, *overrides])
    stderr = run_dir.parent / f"stderr_{time.monotonic_ns()}.txt"
    env = subprocess_env()
    command = [sys.executable, "-m", "physlearn", "experiment", "compare", "--no-progress", *args]
    with open(stderr, "w") as err:  # the child keeps its own copy of the descriptor
        proc = subprocess.Popen(
            command, stdout=subprocess.PIPE, stderr=err, text=True, env=env, cwd=run_dir.parent, start_new_session=True
        )
    return proc, stderr


def wait_for_line(proc: subprocess.Popen, prefix: str) -> None:
    for line in proc.stdout:
        if line.startswith(prefix):
            return
    raise AssertionError(f"the job ended (status {proc.wait()}) before printing {prefix!r}")


def wait_until(condition, what: str, seconds: float = 180.0) -> None:
    deadline = time.monotonic() + seconds
    while not condition():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.2)


def epochs_logged(predictor_dir: Path) -> list[int]:
    metrics = predictor_dir / "metrics.jsonl"
    if not metrics.exists():
        return []
    lines = [json.loads(line) for line in metrics.read_text().splitlines() if line.strip()]
    return [int(m["predictor/epoch"]) for m in lines if "predictor/epoch" in m]


def unit_frames(unit_dir: Path) -> list[int]:
    """The evaluated frames of the one unit under ``unit_dir`` (empty before its first curve is filed)."""
    curves = sorted(unit_dir.glob("*/curve.json"))
    return json.loads(curves[0].read_text())["frames"] if curves else []


def test_a_signal_in_pre_training_stops_the_job_and_a_rerun_resumes_that_stage(tmp_path):
    run_dir = tmp_path / "cmp"
    predictor = run_dir / "pretrain" / "predictor"
    catch = run_dir / "pretrain" / "catch"

    # SIGTERM during predictor pre-training (a budget far beyond what it reaches).
    proc, stderr = start(run_dir, "pretrain.epochs=100000")
    wait_for_line(proc, "stage: predictor pre-training")
    wait_until(lambda: len(epochs_logged(predictor)) >= 2, "two pre-training epochs")
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=120) == EXIT_STOPPED
    assert "stopped: during predictor pre-training" in stderr.read_text()
    assert not (predictor / "done.json").exists()
    assert not catch.exists() and not (run_dir / "units").exists() and not (run_dir / "report.md").exists()
    stopped_at = json.loads((predictor / "checkpoints" / "latest.json").read_text())["epoch"]
    assert stopped_at >= 2

    # The re-run resumes that stage (to a budget just past where it stopped), marks it done, and a SIGINT in catch
    # pre-training then stops the job there.
    proc, stderr = start(run_dir, f"pretrain.epochs={stopped_at + 2}")
    wait_for_line(proc, "stage: catch pre-training")
    time.sleep(1.0)
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=120) == EXIT_STOPPED
    assert "stopped: during catch pre-training" in stderr.read_text()
    assert epochs_logged(predictor) == list(range(1, stopped_at + 3)), "the stage restarted instead of resuming"
    assert json.loads((predictor / "done.json").read_text())["epochs"] == stopped_at + 2
    assert not (catch / "done.json").exists()
    assert not (run_dir / "units").exists() and not (run_dir / "report.md").exists()


def test_sigterm_in_ray_mode_stops_the_units_stage_and_a_rerun_finishes_the_job(tmp_path):
    # Ray mode (rollout workers are Ray actors): ray.init must leave the job's SIGTERM handler in place.
    run_dir = tmp_path / "cmp"
    ray_mode = ("serial=false", "methods=[random]", "pretrain.epochs=1")
    proc, stderr = start(run_dir, *ray_mode, "active.frames=100000000", "active.checkpoint_every_s=0")
    wait_for_line(proc, "stage: units")
    unit = run_dir / "units" / "random"
    time.sleep(5.0)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=180) == EXIT_STOPPED, stderr.read_text()[-2000:]
    assert "stopped: during units" in stderr.read_text()
    assert "SIGTERM received" not in stderr.read_text()  # Ray's own handler would have aborted the driver
    assert not (run_dir / "report.md").exists()

    # How far the stopped unit got depends on the machine's speed; the re-run asks for a budget just past it (as
    # the pre-training test does), so it resumes the unit rather than finding it finished under another config.
    stopped_frames = unit_frames(unit)
    budget = max(stopped_frames) + 600 if stopped_frames else 600
    finished = subprocess.run(
        [sys.executable, "-m", "physlearn", "experiment", "compare", "--no-progress"]
        + set_args([f"run_dir={run_dir}", *TINY, *ray_mode, f"active.frames={budget}"]),
        capture_output=True,
        text=True,
        env=subprocess_env(),
        cwd=tmp_path,
        timeout=600,
    )
    assert finished.returncode == 0, finished.stderr[-2000:]
    assert (run_dir / "report.md").exists()
    resumed_frames = unit_frames(unit)
    assert resumed_frames[-1] >= budget
    assert resumed_frames[: len(stopped_frames)] == stopped_frames, "the unit restarted instead of resuming"
