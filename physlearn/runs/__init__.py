"""Run directories, metrics, TensorBoard, checkpoints and clean interruption: shared by every job.

``runs/<name>/`` holds ``config.yaml``, TensorBoard events, ``metrics.jsonl``, ``checkpoints/``
and whatever plots, videos and reports the job writes (docs/architecture.md, the comparison's stages).

A run directory is a job's record, so :func:`prepare_run` guards it:

- **No silent reuse.** A directory that already holds a checkpoint is refused unless the job is
  told ``--resume`` (continue it) or ``--overwrite`` (start again: its checkpoints, metrics and
  TensorBoard events are removed, so ``--resume`` can never pick a stale later epoch).
- **One process at a time.** A lock file (``run.lock``: pid, host, start time, command) keeps a
  second process out with one line naming the holder; the lock of a process that died (same host,
  pid gone) is taken over.
- **Validated before written.** Nothing in the directory changes until the job writes its first
  metric or checkpoint (or calls :meth:`Run.begin`): a bad config, checkpoint or setup found while
  the job is being built leaves the directory exactly as it was.

Checkpoints are a ``.pt`` file of tensors and state dicts loaded with
``torch.load(weights_only=True)``, beside a ``.json`` of config, versions and counters: its manifest,
recording the ``.pt``'s sha256, so a pair that does not match is refused by :func:`load_checkpoint`
and skipped by :meth:`Run.latest_checkpoint`. The manifest is written first and also keeps the
metadata of the ``.pt`` it replaces, so a kill between the two renames leaves the old checkpoint
loadable under the same name (:mod:`~physlearn.runs.checkpoints`). Each file is written to a
temporary name and renamed, so a run killed mid-write never leaves a torn file.

The package's modules, one concern each: :mod:`~physlearn.runs.directory` (:class:`Run`),
:mod:`~physlearn.runs.checkpoints`, :mod:`~physlearn.runs.lock`, :mod:`~physlearn.runs.prepare` (:func:`prepare_run`)
and :mod:`~physlearn.runs.signals` (clean interruption); every public name is importable from ``physlearn.runs``.
"""

from __future__ import annotations

from physlearn.runs.checkpoints import TENSORS_SHA256, load_checkpoint, save_checkpoint
from physlearn.runs.directory import CHECKPOINT_DIR, CONFIG_FILE, METRICS_FILE, Run
from physlearn.runs.lock import LOCK_FILE, RunLock
from physlearn.runs.prepare import check_writable_dir, has_checkpoint, prepare_run
from physlearn.runs.signals import (
    REARM_INTERVAL_S,
    Stopped,
    StopRequested,
    StopSignal,
    begin_command,
    graceful_stop,
    raise_if_stop_requested,
    raise_if_stopped_at_start,
    saving,
    stop_at_once,
    stop_on_signals,
    stopped_after_checkpoint,
)

__all__ = [
    "CHECKPOINT_DIR",
    "CONFIG_FILE",
    "LOCK_FILE",
    "METRICS_FILE",
    "REARM_INTERVAL_S",
    "TENSORS_SHA256",
    "Run",
    "RunLock",
    "StopRequested",
    "StopSignal",
    "Stopped",
    "begin_command",
    "check_writable_dir",
    "graceful_stop",
    "has_checkpoint",
    "load_checkpoint",
    "prepare_run",
    "raise_if_stop_requested",
    "raise_if_stopped_at_start",
    "save_checkpoint",
    "saving",
    "stop_at_once",
    "stop_on_signals",
    "stopped_after_checkpoint",
]
