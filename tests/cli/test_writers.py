"""Every writer holds its output alone and keeps only what its config made (issue 23, items 1-2).

Real processes race on one output: a second ``data generate`` (plain or ``--overwrite``) on a set being written is
refused in one line naming the writer, and the first one's set verifies; ``--overwrite`` swaps a complete new set
in, so a stopped replacement leaves the old set intact. A comparison's stage is reused only when the config that
made it is the one asked for.
"""

from __future__ import annotations

import json
import signal
import subprocess
import time
from pathlib import Path

from under_test import start_physlearn, subprocess_env

from physlearn.cli.main import main
from physlearn.config_files import resolve_config_path
from physlearn.data.generate import DataConfig, generate, staging_dir
from physlearn.data.shards import MANIFEST, PARTIAL, load_trials
from physlearn.runs import LOCK_FILE

ENV = subprocess_env()
DATA_TEST = str(resolve_config_path("data/test"))
#: One trial per shard of 300 frames: a set that takes a subprocess a few seconds, shard by shard.
SMALL_SET = ["--set", "trials_per_shard=1", "--set", "workers=0", "--set", "frames_per_trial=300", "--no-progress"]


def _generate_args(out: Path, *extra: str) -> list[str]:
    return ["data", "generate", "--config", DATA_TEST, *SMALL_SET, "--out", str(out), *extra]


def _wait_for(condition, proc: subprocess.Popen, timeout: float = 120.0) -> None:
    deadline = time.time() + timeout
    while not condition():
        assert proc.poll() is None, f"ended early ({proc.returncode}): {proc.stderr.read()[-2000:]}"
        assert time.time() < deadline, "timed out"
        time.sleep(0.05)


def _physlearn(args: list[str], cwd: Path) -> subprocess.Popen:
    """A real ``python -m physlearn ARGS`` process, its output captured (the other writer is this process)."""
    return start_physlearn(cwd, *args)


def test_a_second_data_generate_on_a_set_being_written_is_refused_and_the_first_set_verifies(tmp_path, capsys):
    out = tmp_path / "set"
    first = _physlearn(_generate_args(out, "--set", "trials=8"), tmp_path)
    try:
        _wait_for(lambda: (out / PARTIAL).exists() and (out / LOCK_FILE).exists(), first)
        for extra in ([], ["--overwrite"]):  # the same command, and a replacement with another config
            status = main(_generate_args(out, "--set", "trials=3", "--set", "seed=9", *extra))
            err = capsys.readouterr().err
            assert status == 2, err
            assert f"in use by pid {first.pid}" in err and len(err.strip().splitlines()) == 1
        assert first.wait(timeout=180) == 0, first.stderr.read()
    finally:
        first.kill()
    trials = load_trials(out)  # every checksum matches the manifest
    assert trials.n_trials == 8
    assert not (out / LOCK_FILE).exists()


def _tiny(trials: int, seed: int) -> DataConfig:
    return DataConfig(trials=trials, seed=seed, frames_per_trial=60, trials_per_shard=1, workers=0)


def test_overwrite_swaps_a_complete_set_in_and_a_stopped_replacement_leaves_the_old_set_intact(tmp_path):
    out = tmp_path / "set"
    generate(_tiny(2, 0), out, progress=False)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    staging = staging_dir(out)

    def after_one_shard() -> bool:
        return len(list(staging.glob("shard_*.npz"))) >= 1

    try:
        generate(_tiny(3, 9), out, progress=False, stop=after_one_shard, overwrite=True)
        raise AssertionError("the stop was not honoured")
    except Exception as exc:  # Stopped: the replacement is partial
        assert "partial" in str(exc)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before  # the old set, untouched
    manifest = generate(_tiny(3, 9), out, progress=False, overwrite=True)  # the same command finishes it
    assert manifest["trials"] == 3 and load_trials(out).n_trials == 3
    assert json.loads((out / MANIFEST).read_text())["seed"] == 9
    assert not staging.exists() and not (out / LOCK_FILE).exists()


#: A comparison whose predictor pre-training takes seconds (serial, one passive unit, no video); the test sets the
#: unit's budget and the epochs.
TINY_COMPARE = [
    "serial=true",
    "parallel_units=1",
    "worlds=1",
    "seeds=1",
    "methods=[passive]",
    "video_actions=0",
    "pretrain.train_trials=2",
    "pretrain.test_trials=1",
    "pretrain.frames_per_trial=70",
    "pretrain.epoch_samples=64",
    "pretrain.batch_size=32",
    "active.eval_every=300",
    "active.test_trials=1",
    "active.test_samples=200",
    "active.rollout.worlds_per_worker=4",
    "active.rollout.chunk_actions=4",
]


def _compare_args(run_dir: Path, *overrides: str) -> list[str]:
    words = [w for o in (*TINY_COMPARE, f"run_dir={run_dir}", *overrides) for w in ("--set", o)]
    return ["experiment", "compare", "--no-progress", *words]


def test_a_comparison_is_locked_refuses_a_stale_stage_and_overwrite_redoes_every_stage(tmp_path, capsys):
    run_dir = tmp_path / "cmp"
    done = run_dir / "pretrain" / "predictor" / "done.json"
    # A real process pre-trains for 1 epoch, then runs a unit far too long to finish before its SIGTERM.
    first = _physlearn(_compare_args(run_dir, "pretrain.epochs=1", "active.frames=1000000"), tmp_path)
    try:
        _wait_for(done.exists, first, timeout=240)
        assert main(_compare_args(run_dir, "pretrain.epochs=1", "active.frames=600")) == 2
        err = capsys.readouterr().err
        assert f"in use by pid {first.pid}" in err and len(err.strip().splitlines()) == 1
        first.send_signal(signal.SIGTERM)
        assert first.wait(timeout=120) == 0
    finally:
        first.kill()
    assert "stopped:" in first.stderr.read()
    # Asked for 2 epochs, the 1-epoch predictor is refused, naming the key; nothing is written.
    marker = done.read_bytes()
    assert main(_compare_args(run_dir, "pretrain.epochs=2", "active.frames=600")) == 2
    err = capsys.readouterr().err
    assert "pretrain.epochs (was 1, asked 2)" in err and "--overwrite" in err and len(err.strip().splitlines()) == 1
    assert done.read_bytes() == marker and not (run_dir / "report.md").exists()
    # --overwrite redoes every stage: the predictor is pre-trained for 2 epochs, the stopped unit starts again.
    assert main([*_compare_args(run_dir, "pretrain.epochs=2", "active.frames=600"), "--overwrite"]) == 0
    assert json.loads(done.read_text())["epochs"] == 2
    assert "epochs: 2," in (run_dir / "report.md").read_text()
    assert not (run_dir / LOCK_FILE).exists()
