"""A run directory (:class:`Run`): metrics lines, TensorBoard scalars, checkpoints, and the config saved on the
first write."""

from __future__ import annotations

import json
import math
import time
import weakref
from pathlib import Path
from typing import Any

from physlearn.runs.checkpoints import _pair_matches, manifest_entries, save_checkpoint, saved_files
from physlearn.runs.lock import RunLock

CHECKPOINT_DIR = "checkpoints"
METRICS_FILE = "metrics.jsonl"
CONFIG_FILE = "config.yaml"
_EVENTS_GLOB = "events.out.tfevents.*"


class Run:
    """One job's directory: metrics lines, TensorBoard scalars and checkpoints.

    Built by :func:`prepare_run` (locked, with the config to save on the first write), or directly as
    ``Run(root)`` to read a directory or write into it without those guards.
    """

    def __init__(
        self,
        root: str | Path,
        tensorboard: bool = True,
        *,
        config: Any = None,
        clear: bool = False,
        lock: RunLock | None = None,
    ):
        self.root = Path(root)
        if lock is None:
            self.root.mkdir(parents=True, exist_ok=True)
        self._writer = None
        self._tensorboard = tensorboard
        self._pending_config = config
        self._clear = clear
        self._lock = lock
        if lock is not None:
            # Released by close(), or when the Run is dropped (an exception in a long-lived Ray worker), or at exit.
            weakref.finalize(self, lock.release)
        self._begun = config is None and not clear

    @property
    def checkpoint_dir(self) -> Path:
        return self.root / CHECKPOINT_DIR

    def begin(self) -> None:
        """Make the directory this run's: clear a replaced run's files and save the config (once, on first write)."""
        if self._begun:
            return
        self._begun = True
        if self._clear:
            _clear_run_files(self.root)
        if self._pending_config is not None:
            from physlearn.config import save_config

            save_config(self._pending_config, self.root / CONFIG_FILE)

    @property
    def writer(self):
        """A TensorBoard ``SummaryWriter`` on the run directory, opened on first use."""
        if self._writer is None and self._tensorboard:
            from torch.utils.tensorboard import SummaryWriter

            self.begin()
            self._writer = SummaryWriter(str(self.root))
        return self._writer

    def log(self, step: int, metrics: dict[str, float]) -> None:
        """Append ``metrics`` (tags such as ``predictor/test_loss``) to metrics.jsonl and TensorBoard."""
        self.begin()
        clean = {k: float(v) for k, v in metrics.items() if v is not None and math.isfinite(float(v))}
        path = self.root / METRICS_FILE
        try:
            with open(path, "a") as handle:
                handle.write(json.dumps({"step": int(step), "time": time.time(), **clean}) + "\n")
        except OSError as exc:  # a full disk: name the file (a write's error names none)
            raise OSError(exc.errno, exc.strerror, str(path)) from exc
        if self.writer is not None:
            for tag, value in clean.items():
                self.writer.add_scalar(tag, value, int(step))

    def read_metrics(self) -> list[dict]:
        """The metric lines; a line torn by a kill mid-append is skipped."""
        path = self.root / METRICS_FILE
        if not path.exists():
            return []
        lines = []
        for line in path.read_text(errors="replace").splitlines():
            try:
                lines.append(json.loads(line))
            except json.JSONDecodeError:
                continue
        return lines

    def save_checkpoint(self, name: str, tensors: dict[str, Any], meta: dict[str, Any]) -> Path:
        """Write ``<name>.pt`` (state dicts, tensors) and ``<name>.json`` (config, counters) atomically."""
        self.begin()
        return save_checkpoint(self.checkpoint_dir / name, tensors, meta)

    def latest_checkpoint(self) -> Path | None:
        """The newest consistent checkpoint's ``.pt`` path, by the ``step`` its ``.pt`` was saved with, or None.

        A pair whose ``.pt`` matches no metadata of its ``.json`` is skipped; one killed between a save's two renames
        counts with the step of the ``.pt`` still in place (its manifest's replaced entry, see
        :mod:`physlearn.runs.checkpoints`).
        """
        candidates = []
        for meta_path in saved_files(self.checkpoint_dir, ".json"):
            try:
                manifest = json.loads(meta_path.read_text())
            except (OSError, UnicodeDecodeError, json.JSONDecodeError, RecursionError):
                continue
            pt = meta_path.with_suffix(".pt")
            if not pt.exists():
                continue
            for meta in manifest_entries(manifest):
                step = meta.get("step", -1)
                if isinstance(step, (int, float)) and not isinstance(step, bool):
                    candidates.append((step, meta_path.stat().st_mtime, str(pt), meta))
        for _, _, pt, meta in sorted(candidates, key=lambda candidate: candidate[:3], reverse=True):
            if _pair_matches(Path(pt), meta):
                return Path(pt)
        return None

    def close(self) -> None:
        if self._writer is not None:
            self._writer.flush()
            self._writer.close()
            self._writer = None
        if self._lock is not None:
            self._lock.release()
            self._lock = None


def _clear_run_files(root: Path) -> None:
    """Remove what a replaced run left that this one would otherwise mix with its own (``--overwrite``)."""
    checkpoints = root / CHECKPOINT_DIR
    for pattern in ("*.pt", "*.json"):
        for path in checkpoints.glob(pattern):
            path.unlink(missing_ok=True)
    for path in [root / METRICS_FILE, root / CONFIG_FILE, *root.glob(_EVENTS_GLOB)]:
        path.unlink(missing_ok=True)
