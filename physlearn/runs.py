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
``torch.load(weights_only=True)``, beside a ``.json`` of config, versions and counters. The ``.pt``
is written first and the ``.json`` last, as its manifest: it records the ``.pt``'s sha256, so a kill
between the two renames leaves a pair that :func:`load_checkpoint` refuses and
:meth:`Run.latest_checkpoint` skips (the previous good checkpoint is used). Each file is written to
a temporary name and renamed, so a run killed mid-write never leaves a torn file.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import os
import pickle
import shlex
import signal
import socket
import sys
import tempfile
import time
import weakref
import zipfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from physlearn.atomic import atomic_output, write_text
from physlearn.errors import InputError
from physlearn.userfiles import parse_json, read_bytes, read_json

CHECKPOINT_DIR = "checkpoints"
METRICS_FILE = "metrics.jsonl"
CONFIG_FILE = "config.yaml"
LOCK_FILE = "run.lock"
#: The checkpoint metadata key holding the sha256 of its ``.pt`` (the pair's consistency check).
TENSORS_SHA256 = "tensors_sha256"
_EVENTS_GLOB = "events.out.tfevents.*"


class Stopped(Exception):
    """A job stopped on request (SIGINT/SIGTERM) after saving what it had: the whole command ends here.

    Raised by a stage that cannot return a complete result (e.g. a data set cut short), so that no later
    stage runs on it; :func:`physlearn.cli.main.main` prints the message as one line and exits with
    :data:`physlearn.cli.main.EXIT_STOPPED`.
    """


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
        """The newest consistent checkpoint's ``.pt`` path, by the ``step`` in its JSON, or None.

        A pair whose ``.pt`` does not match its ``.json`` (a kill between the two renames) is skipped.
        """
        candidates = []
        for meta_path in self.checkpoint_dir.glob("*.json"):
            try:
                meta = json.loads(meta_path.read_text())
            except (OSError, UnicodeDecodeError, json.JSONDecodeError, RecursionError):
                continue
            pt = meta_path.with_suffix(".pt")
            step = meta.get("step", -1) if isinstance(meta, dict) else -1
            if pt.exists() and isinstance(step, (int, float)) and not isinstance(step, bool):
                candidates.append((step, meta_path.stat().st_mtime, str(pt), meta))
        for _, _, pt, meta in sorted(candidates, reverse=True):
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


# -- checkpoints ---------------------------------------------------------------------------------


def save_checkpoint(path: str | Path, tensors: dict[str, Any], meta: dict[str, Any]) -> Path:
    """Atomically write ``path.pt``, then ``path.json`` (the manifest, holding the ``.pt``'s sha256).

    A second Ctrl-C while it writes ends the command only after the pair is complete (:func:`saving`), so the
    checkpoint a stop was saving is kept.
    """
    with saving():
        return _save_checkpoint(path, tensors, meta)


def _save_checkpoint(path: str | Path, tensors: dict[str, Any], meta: dict[str, Any]) -> Path:
    # torch only where a checkpoint is touched: every command imports this module (run directories, signals), and
    # torch's import costs about a second that `physlearn data ...` and `--help` need not pay.
    import torch

    base = Path(path).with_suffix("")
    base.parent.mkdir(parents=True, exist_ok=True)
    pt, js = base.with_suffix(".pt"), base.with_suffix(".json")
    buffer = io.BytesIO()
    torch.save(tensors, buffer)
    data = buffer.getvalue()
    with atomic_output(pt) as temp:
        temp.write_bytes(data)
    manifest = {**meta, TENSORS_SHA256: hashlib.sha256(data).hexdigest()}
    write_text(js, json.dumps(manifest, indent=2, default=_json_default))
    return pt


def _json_default(value: Any) -> Any:
    if hasattr(value, "tolist"):
        return value.tolist()
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")


def _pair_matches(pt: Path, meta: dict[str, Any], data: bytes | None = None) -> bool:
    """Whether ``pt`` is the file ``meta`` was written with (metadata without a recorded sha256 is trusted)."""
    expected = meta.get(TENSORS_SHA256)
    if expected is None:
        return True
    try:
        data = pt.read_bytes() if data is None else data
    except OSError:
        return False
    return hashlib.sha256(data).hexdigest() == expected


def _non_finite_tensor(value: Any, name: str = "") -> str | None:
    """The name of the first floating-point tensor in ``value`` (nested dicts/lists) holding NaN or Inf."""
    import torch  # see save_checkpoint: only where checkpoints are touched

    if isinstance(value, torch.Tensor):
        if value.is_floating_point() and value.numel() and not bool(torch.isfinite(value).all()):
            return name or "tensor"
        return None
    if isinstance(value, dict):
        items = value.items()
    elif isinstance(value, (list, tuple)):
        items = enumerate(value)
    else:
        return None
    for key, item in items:
        found = _non_finite_tensor(item, f"{name}.{key}" if name else str(key))
        if found:
            return found
    return None


def load_checkpoint(path: str | Path) -> tuple[dict[str, Any], dict[str, Any]]:
    """Read a checkpoint written by :func:`save_checkpoint`: (tensors, meta).

    A missing file, a file that is not a checkpoint, a missing or corrupt JSON, a ``.pt`` that is not the
    one its JSON was written with, or NaN/Inf in any weight raises :class:`InputError` naming the file.
    """
    import torch  # see save_checkpoint: only where checkpoints are touched

    given = Path(path)
    pt = given if given.suffix == ".pt" else given.with_suffix(".pt")
    js = pt.with_suffix(".json")
    if not pt.exists():
        if pt.is_symlink():
            raise InputError(str(pt), "is a symbolic link that leads nowhere (broken, or a loop)")
        if pt != given:
            raise InputError(str(given), f"is not a checkpoint .pt, and there is no {pt.name} beside it")
        raise InputError(str(pt), "no such checkpoint")
    data = read_bytes(pt, "checkpoint")
    try:
        tensors = torch.load(io.BytesIO(data), map_location="cpu", weights_only=True)
    except (
        RuntimeError,
        pickle.UnpicklingError,
        zipfile.BadZipFile,
        EOFError,
        ValueError,
        OSError,
        AttributeError,
        TypeError,
    ) as exc:
        raise InputError(str(pt), f"is not a physlearn checkpoint ({type(exc).__name__})") from None
    if not isinstance(tensors, dict):
        raise InputError(str(pt), "is not a physlearn checkpoint (no state dict)")
    if not js.exists():
        raise InputError(str(js), "checkpoint metadata is missing")
    meta = read_json(js, "checkpoint metadata")
    if not isinstance(meta, dict):
        raise InputError(str(js), "checkpoint metadata must be a JSON object")
    if not _pair_matches(pt, meta, data):
        raise InputError(
            str(pt), f"does not match its metadata {js.name} (a save was interrupted); use an earlier checkpoint"
        )
    bad = _non_finite_tensor(tensors)
    if bad:
        raise InputError(str(pt), f"holds NaN or infinite values in {bad}")
    return tensors, meta


# -- the run lock --------------------------------------------------------------------------------


def _process_start(pid: int) -> str | None:
    """The start time of ``pid`` in clock ticks (Linux), to tell a live holder from a reused pid."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return stat.rsplit(")", 1)[1].split()[19]


def _alive(pid: int, start: str | None) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    now = _process_start(pid)
    return start is None or now is None or now == start


class RunLock:
    """``run.lock`` in a run directory: created exclusively with its content, so there is never a half-written lock."""

    def __init__(self, root: Path):
        self.path = root / LOCK_FILE
        self.held = False

    def _content(self) -> str:
        holder = {
            "pid": os.getpid(),
            "host": socket.gethostname(),
            "start": _process_start(os.getpid()),
            "since": time.strftime("%Y-%m-%d %H:%M:%S"),
            "command": shlex.join(["physlearn", *sys.argv[1:]]) if sys.argv else "physlearn",
        }
        return json.dumps(holder)

    def acquire(self) -> None:
        for _ in range(3):
            # An exclusive hard link of a complete temporary file (not the atomic writer's rename, which
            # replaces): exactly one process creates the lock, and its content is whole from the start.
            handle, temp = tempfile.mkstemp(prefix=f".{LOCK_FILE}.", dir=self.path.parent)
            try:
                with os.fdopen(handle, "w") as out:
                    out.write(self._content())
                os.link(temp, self.path)
            except FileExistsError:
                pass
            else:
                self.held = True
                return
            finally:
                os.unlink(temp)
            holder = self._holder()
            if holder is not None and not self._stale(holder):
                raise InputError(
                    str(self.path.parent), f"in use by {_describe(holder)}; wait for it to finish or stop it"
                )
            self.path.unlink(missing_ok=True)  # a dead process's lock (or this process's own): take it over
        raise InputError(str(self.path.parent), "could not take the run lock (another process keeps taking it)")

    def _holder(self) -> dict | None:
        try:
            holder = parse_json(self.path.read_text(), str(self.path))
        except (OSError, UnicodeDecodeError, InputError):
            return None
        return holder if isinstance(holder, dict) and isinstance(holder.get("pid"), int) else None

    @staticmethod
    def _stale(holder: dict) -> bool:
        if holder.get("host") != socket.gethostname():
            return False  # another machine's process: cannot tell, so it keeps the lock
        if holder["pid"] == os.getpid():
            return True
        return not _alive(holder["pid"], holder.get("start"))

    def release(self) -> None:
        if not self.held:
            return
        self.held = False
        holder = self._holder()
        if holder is not None and holder.get("pid") == os.getpid():
            self.path.unlink(missing_ok=True)


def _describe(holder: dict) -> str:
    where = f"pid {holder['pid']} on {holder.get('host', '?')} since {holder.get('since', '?')}"
    return f"{where} (`{holder.get('command', '?')}`)"


# -- preparing a run -----------------------------------------------------------------------------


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
    """Whether a run directory holds any checkpoint (consistent or not): it holds a run's work."""
    return any((Path(root) / CHECKPOINT_DIR).glob("*.pt"))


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
                for pt in sorted((root / CHECKPOINT_DIR).glob("*.pt")):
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


# -- clean interruption --------------------------------------------------------------------------


#: How often a polled :class:`StopRequested` re-installs its handlers (see there), in seconds.
REARM_INTERVAL_S = 0.5


class StopRequested:
    """Set by SIGINT/SIGTERM inside :func:`graceful_stop`; long loops poll it and checkpoint before leaving.

    Polling it also keeps its handlers installed (at most every :data:`REARM_INTERVAL_S`): Ray replaces the
    SIGTERM handler whenever it connects, which :func:`~physlearn.ray_session.init_ray` repairs, but an
    implicit connect (the first ``ray.put`` or ``.remote`` before ``init_ray``) would otherwise leave Ray's
    abort-on-SIGTERM in place for the rest of the job.
    """

    def __init__(self, handler=None) -> None:
        self.requested = False
        self.signal_name: str | None = None
        self._handler = handler
        self._armed_at = time.monotonic()

    def __bool__(self) -> bool:
        if not self.requested and self._handler is not None:
            now = time.monotonic()
            if now - self._armed_at >= REARM_INTERVAL_S:
                self._armed_at = now
                _install(self._handler)
        return self.requested


def stopped_after_checkpoint(signal_name: str | None, checkpoint: Any) -> Stopped:
    """The :class:`Stopped` a training command raises after its result line: the stderr line says what was saved."""
    by = f"by {signal_name}" if signal_name else "on a signal"
    return Stopped(f"{by}; checkpoint {checkpoint} saved; run the same command with --resume to continue")


def _install(handler) -> dict:
    """Install ``handler`` for SIGINT and SIGTERM (main thread only); returns the handlers it replaced."""
    previous = {}
    for sig in (signal.SIGINT, signal.SIGTERM):
        try:
            previous[sig] = signal.signal(sig, handler)
        except ValueError:  # not in the main thread: leave signals alone
            pass
    return previous


_saves_in_progress = 0
_interrupt_pending = False


@contextmanager
def saving() -> Iterator[None]:
    """A save that a second stop signal must not cut: the signal's KeyboardInterrupt is raised when it is done."""
    global _saves_in_progress, _interrupt_pending
    _saves_in_progress += 1
    try:
        yield
    finally:
        _saves_in_progress -= 1
    if _saves_in_progress == 0 and _interrupt_pending:
        _interrupt_pending = False
        raise KeyboardInterrupt


def _interrupt_after_saving() -> None:
    """A second stop signal: KeyboardInterrupt now, or once the save in progress is complete."""
    global _interrupt_pending
    if _saves_in_progress:
        _interrupt_pending = True
        return
    raise KeyboardInterrupt


def _interrupt(signum, frame):
    """After a stop was requested and the job saved: a further signal ends the command (exit 130)."""
    _interrupt_after_saving()


def _stop_now(signum, frame):
    """Before any job loop listens (imports, validation) or in a command without one: stop here, keep what is written.

    Every output is written whole to a temporary name and renamed (:mod:`physlearn.atomic`), so ending at any
    point leaves what was there; the CLI prints one ``stopped:`` line and exits 0, not the shell's 130 or 143.
    """
    raise Stopped(f"by {signal.Signals(signum).name}; every file written so far is kept whole")


#: The signal the process's first handlers (:func:`stop_on_signals`) received, if any. Raising from a signal handler
#: reaches whatever code the main thread is in, and during start-up's imports that is often a library's
#: ``try: ... except Exception`` or a metadata lookup, which swallowed the Stopped or turned it into another error
#: (seen on a fresh clone: a SIGTERM during start-up then ran ``simulate`` to its end, another ended in a traceback,
#: and a wait for a Ray cluster ran its whole timeout). So until the command begins (:func:`begin_command`) a
#: signal is only recorded, and from then on it raises as well; the record also stops a job loop or a Ray wait that
#: starts after an exception was swallowed (:func:`raise_if_stopped_at_start`).
_signal_at_start: int | None = None
_command_begun = False


def _stop_at_start(signum, frame):
    global _signal_at_start
    _signal_at_start = signum
    if _command_begun:
        _stop_now(signum, frame)


def stop_on_signals() -> None:
    """Install the process's first handlers for SIGINT and SIGTERM: record the signal during start-up, and stop
    the command where it is (:func:`_stop_now`) once it has begun."""
    _install(_stop_at_start)


def raise_if_stopped_at_start() -> None:
    """:class:`Stopped` if a signal reached the process's first handlers (even where its exception was swallowed)."""
    if _signal_at_start is not None:
        raise Stopped(f"by {signal.Signals(_signal_at_start).name}; every file written so far is kept whole")


def begin_command() -> None:
    """Start-up is over: a signal recorded during it stops the command here, and a later one where it is."""
    global _command_begun
    _command_begun = True
    raise_if_stopped_at_start()


@contextmanager
def stop_at_once() -> Iterator[None]:
    """For work that saves nothing (an evaluation that prints a table): SIGINT/SIGTERM stop it where it is, with
    :class:`Stopped` (one ``stopped:`` line, exit 0), even inside a long draw that polls no flag."""
    previous = _install(_stop_now)
    try:
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)


@contextmanager
def graceful_stop() -> Iterator[StopRequested]:
    """Turn Ctrl-C and SIGTERM into a flag, so a job can write a last checkpoint and exit cleanly.

    A second signal while stopping raises KeyboardInterrupt as usual, also after the block (the job saved, and is
    ending: exit 130, never the shell's 143 of a default handler put back). ``ray.init`` replaces the SIGTERM
    handler; :func:`physlearn.ray_session.init_ray` puts this one back after it, and polling the flag
    re-installs it (see :class:`StopRequested`).
    """
    stop = StopRequested()
    if _signal_at_start is not None:  # received (and perhaps swallowed) before this job listened
        stop.requested = True
        stop.signal_name = signal.Signals(_signal_at_start).name

    def handler(signum, frame):
        if stop.requested:
            _interrupt_after_saving()
            return
        stop.requested = True
        stop.signal_name = signal.Signals(signum).name

    previous = _install(handler)
    if previous:
        stop._handler = handler
    try:
        yield stop
    finally:
        for sig, old in previous.items():
            signal.signal(sig, _interrupt if stop.requested else old)
