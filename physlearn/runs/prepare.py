"""Preparing a run directory for a job: writable, locked, no silent reuse of a run's work (``--resume`` or
``--overwrite``), nothing changed until the job's first write."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from physlearn.errors import InputError
from physlearn.runs.checkpoints import load_checkpoint, saved_files
from physlearn.runs.directory import CHECKPOINT_DIR, Run
from physlearn.runs.lock import RunLock


def check_writable_dir(path: Path, what: str = "run directory") -> None:
    """An output directory (a run's, a data set's) must be, or be creatable as, a directory this process can write.

    Checked before any work, so a bad path is one :class:`InputError` naming it (``what`` says which directory it is)
    rather than a failure after the work.
    """
    if path.exists() and not path.is_dir():
        raise InputError(str(path), f"{what} exists and is not a directory")
    ancestor = path
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise InputError(str(path), f"cannot create the {what}: {ancestor} is a file")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise InputError(str(path), f"cannot write the {what}: {ancestor} is not writable")


def has_checkpoint(root: str | Path) -> bool:
    """Whether a run directory holds any checkpoint (consistent or not; not a killed save's temporary): a run's work."""
    return bool(saved_files(Path(root) / CHECKPOINT_DIR, ".pt"))


def prepare_run(
    config: Any, resume: bool, overwrite: bool = False, tensorboard: bool = True
) -> tuple[Run, Path | None]:
    """Lock the run directory of ``config.run_dir`` and, with ``resume``, find (and check) its latest checkpoint.

    Without ``resume`` a directory holding a checkpoint is refused unless ``overwrite``; resuming a
    directory without one is refused. The resolved config is saved, and (starting afresh) the previous
    run's files removed, only on the run's first write (see :class:`Run`), so an error found while the
    job is built leaves the directory as it was. Every refusal is an :class:`InputError`.
    """
    if resume and overwrite:
        raise InputError("--resume/--overwrite", "give one of them: continue the run, or start it again")
    root = Path(config.run_dir)
    check_writable_dir(root)
    created = not root.exists()
    try:
        root.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(str(root), f"cannot create the run directory: {exc.strerror}") from None
    lock = RunLock(root)
    try:
        lock.acquire()
        run = Run(root, tensorboard, config=config, clear=not resume, lock=lock)
        checkpoint = run.latest_checkpoint() if resume else None
        if resume:
            if checkpoint is None and has_checkpoint(root):
                for pt in saved_files(root / CHECKPOINT_DIR, ".pt"):
                    load_checkpoint(pt)  # raises what is wrong with it
            if checkpoint is None:
                raise InputError(str(root), "--resume: no checkpoint in this run directory")
            load_checkpoint(checkpoint)  # refuse a garbage or NaN checkpoint before anything runs
        elif has_checkpoint(root) and not overwrite:
            latest = run.latest_checkpoint()
            what = f"checkpoint {latest.name}" if latest else "checkpoints"
            raise InputError(
                str(root), f"already holds a run ({what}); pass --resume to continue it or --overwrite to start again"
            )
    except BaseException:
        lock.release()
        if created:
            _remove_empty(root)
        raise
    return run, checkpoint


def _remove_empty(root: Path) -> None:
    try:
        root.rmdir()
    except OSError:
        pass
