"""Run directories: no silent reuse, one process at a time, nothing written before the inputs are valid,
checkpoint pairs that are one unit, NaN weights refused."""

import json
import os
import socket
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest
import torch
from under_test import subprocess_env

from physlearn.errors import InputError
from physlearn.runs import (
    CONFIG_FILE,
    LOCK_FILE,
    Run,
    check_writable_dir,
    has_checkpoint,
    load_checkpoint,
    prepare_run,
    save_checkpoint,
)
from physlearn.runs.checkpoints import REPLACES


@dataclass
class Config:
    run_dir: str
    value: int = 1


def _run_with_checkpoint(root, value=1):
    run, _ = prepare_run(Config(str(root), value), resume=False)
    run.save_checkpoint("latest", {"w": torch.ones(2)}, {"step": 3})
    run.close()


def test_a_run_directory_with_a_checkpoint_needs_resume_or_overwrite(tmp_path):
    root = tmp_path / "run"
    _run_with_checkpoint(root)
    with pytest.raises(InputError, match="already holds a run .*--resume.*--overwrite"):
        prepare_run(Config(str(root), 2), resume=False)
    assert "value: 1" in (root / CONFIG_FILE).read_text()
    run, checkpoint = prepare_run(Config(str(root), 2), resume=True)
    assert checkpoint == root / "checkpoints" / "latest.pt"
    run.close()
    run, checkpoint = prepare_run(Config(str(root), 3), resume=False, overwrite=True)
    assert (
        checkpoint is None and (root / "checkpoints" / "latest.pt").exists()
    )  # nothing removed before the first write
    run.log(1, {"x": 1.0})
    run.close()
    assert not (root / "checkpoints" / "latest.pt").exists() and "value: 3" in (root / CONFIG_FILE).read_text()
    with pytest.raises(InputError, match="give one of them"):
        prepare_run(Config(str(root)), resume=True, overwrite=True)


def test_nothing_changes_before_the_run_writes(tmp_path):
    root = tmp_path / "run"
    _run_with_checkpoint(root)
    before = {p.name: p.read_bytes() for p in root.rglob("*") if p.is_file()}
    (root / "checkpoints" / "latest.pt").write_bytes(b"garbage")
    with pytest.raises(InputError, match="not a physlearn checkpoint|does not match"):
        prepare_run(Config(str(root), 9), resume=True)
    after = {p.name: p.read_bytes() for p in root.rglob("*") if p.is_file()}
    assert after.keys() == before.keys() and after[CONFIG_FILE] == before[CONFIG_FILE]
    fresh = tmp_path / "new"
    with pytest.raises(InputError, match="no checkpoint"):
        prepare_run(Config(str(fresh)), resume=True)
    assert not fresh.exists()


def test_a_second_process_is_kept_out_naming_the_holder(tmp_path):
    root = tmp_path / "run"
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import time\nfrom types import SimpleNamespace\nfrom physlearn.runs import prepare_run\n"
            f"run, _ = prepare_run(SimpleNamespace(run_dir={str(root)!r}), resume=False)\n"
            "print('locked', flush=True)\ntime.sleep(60)",
        ],
        stdout=subprocess.PIPE,
        text=True,
        env=subprocess_env(),  # the physlearn these tests import, from any working directory
    )
    try:
        assert holder.stdout.readline().strip() == "locked"
        with pytest.raises(InputError) as err:
            prepare_run(Config(str(root)), resume=False)
        assert f"in use by pid {holder.pid} on {socket.gethostname()}" in str(err.value)
        assert "\n" not in str(err.value)
    finally:
        holder.kill()
        holder.wait()
    run, _ = prepare_run(Config(str(root)), resume=False)  # the dead holder's lock is taken over
    assert json.loads((root / LOCK_FILE).read_text())["pid"] == os.getpid()
    run.close()
    assert not (root / LOCK_FILE).exists()


def test_a_lock_of_another_host_is_respected(tmp_path):
    root = tmp_path / "run"
    root.mkdir()
    (root / LOCK_FILE).write_text(json.dumps({"pid": 1, "host": "elsewhere", "since": "now", "command": "physlearn x"}))
    with pytest.raises(InputError, match="in use by pid 1 on elsewhere"):
        prepare_run(Config(str(root)), resume=False)


def test_a_checkpoint_pair_is_one_unit(tmp_path):
    run = Run(tmp_path)
    old = run.save_checkpoint("latest", {"w": torch.zeros(2)}, {"step": 1})
    old_meta = (tmp_path / "checkpoints" / "latest.json").read_bytes()
    run.save_checkpoint("epoch_0001", {"w": torch.zeros(2)}, {"step": 1})
    run.save_checkpoint("latest", {"w": torch.ones(2)}, {"step": 2})
    (tmp_path / "checkpoints" / "latest.json").write_bytes(old_meta)  # a kill between the two renames
    with pytest.raises(InputError, match="does not match its metadata"):
        load_checkpoint(old)
    assert run.latest_checkpoint() == tmp_path / "checkpoints" / "epoch_0001.pt"  # the mismatched pair is skipped


class _Killed(BaseException):
    """A SIGKILL, simulated: raised where a save's next rename would be."""


def _save_killed_after(monkeypatch, run, name, value, renames):
    """``run.save_checkpoint(name, w=value, step=value)`` stopped as a SIGKILL stops it, after ``renames`` of its
    file renames (None: not stopped). The temporary file a real kill leaves is kept beside it (a hard link)."""
    real_replace = os.replace
    done = []

    def replace(source, target):
        if len(done) == renames:
            temp = Path(source)
            os.link(temp, temp.with_name(f"{temp.stem}.left{temp.suffix}"))
            raise _Killed
        done.append(target)
        real_replace(source, target)

    with monkeypatch.context() as patched:
        patched.setattr(os, "replace", replace)
        try:
            run.save_checkpoint(name, {"w": torch.full((2,), float(value))}, {"step": value})
        except _Killed:
            pass


def _loaded(run, name="latest"):
    """(w, step) of the checkpoint that loads under ``name`` and the one --resume picks; each must be one save's."""
    tensors, meta = load_checkpoint(run.checkpoint_dir / f"{name}.pt")
    assert run.latest_checkpoint() == run.checkpoint_dir / f"{name}.pt"
    assert has_checkpoint(run.root) and REPLACES not in meta
    return float(tensors["w"][0]), meta["step"]


def test_a_kill_at_any_point_of_a_save_leaves_a_checkpoint_that_loads(tmp_path, monkeypatch):
    run = Run(tmp_path, tensorboard=False)
    for renames in (0, 1):  # the first save of a name, killed: no checkpoint, by every reader's account
        _save_killed_after(monkeypatch, run, "latest", 1, renames)
        assert run.latest_checkpoint() is None and not has_checkpoint(tmp_path)
        with pytest.raises(InputError, match="no such checkpoint"):
            load_checkpoint(run.checkpoint_dir / "latest.pt")
    _save_killed_after(monkeypatch, run, "latest", 1, None)
    assert _loaded(run) == (1.0, 1)
    for renames, loads in ((0, 1), (1, 1), (None, 2)):  # before, between and after the two renames
        _save_killed_after(monkeypatch, run, "latest", 2, renames)
        assert _loaded(run) == (loads, loads)
        if renames is not None:  # run again, and killed again between the renames: still the save in place
            _save_killed_after(monkeypatch, run, "latest", 3, 1)
            assert _loaded(run) == (1.0, 1)
            _save_killed_after(monkeypatch, run, "latest", 1, None)  # back to the one complete save
    _save_killed_after(monkeypatch, run, "latest", 5, 1)  # the manifest names the new .pt and the one in place
    _save_killed_after(monkeypatch, run, "other", 0, None)  # older: picked only because latest is refused
    (run.checkpoint_dir / "latest.pt").write_bytes((run.checkpoint_dir / "other.pt").read_bytes())
    with pytest.raises(InputError, match="latest.pt: does not match its metadata latest.json"):
        load_checkpoint(run.checkpoint_dir / "latest.pt")  # a .pt matching neither entry is refused as ever
    assert run.latest_checkpoint() == run.checkpoint_dir / "other.pt"


@pytest.mark.parametrize("value", [float("nan"), float("inf"), -float("inf")])
def test_nan_weights_are_refused_where_they_enter(tmp_path, value):
    weights = torch.ones(3)
    weights[1] = value
    path = save_checkpoint(
        tmp_path / "bad", {"model": {"layer.weight": weights}, "optimizer": {"state": {}}}, {"step": 0}
    )
    with pytest.raises(InputError, match=r"NaN or infinite values in model.layer.weight"):
        load_checkpoint(path)


def test_run_paths_under_a_file_are_refused(tmp_path):
    (tmp_path / "file").write_text("x")
    for path in (tmp_path / "file", tmp_path / "file" / "run"):
        with pytest.raises(InputError, match="is a file|not a directory"):
            prepare_run(Config(str(path)), resume=False)


@pytest.mark.parametrize(
    "where, what, problem",
    [
        (lambda t: t / "afile", "set directory", "set directory exists and is not a directory"),
        (lambda t: t / "afile" / "a" / "b", "run directory", "cannot create the run directory: "),
        (lambda t: t / "afile" / "set", "set directory", "cannot create the set directory: "),
    ],
)
def test_an_output_directory_that_cannot_be_one_is_named_with_its_kind(tmp_path, where, what, problem):
    (tmp_path / "afile").write_text("x")
    with pytest.raises(InputError) as err:
        check_writable_dir(where(tmp_path), what)
    assert err.value.field == str(where(tmp_path)) and err.value.problem.startswith(problem)
    check_writable_dir(tmp_path / "new" / "run", what)  # creatable: no error, nothing made yet
    assert not (tmp_path / "new").exists()


def test_data_generate_and_prepare_run_check_their_directories_alike(tmp_path):
    from physlearn.data.generate import DataConfig, generate

    (tmp_path / "afile").write_text("x")
    with pytest.raises(InputError, match="cannot create the set directory: .*afile is a file"):
        generate(DataConfig(trials=2, frames_per_trial=70, trials_per_shard=1, workers=0), tmp_path / "afile" / "set")
    with pytest.raises(InputError, match="cannot create the run directory: .*afile is a file"):
        prepare_run(Config(run_dir=str(tmp_path / "afile" / "run")), resume=False)
