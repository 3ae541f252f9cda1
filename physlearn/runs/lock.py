"""The run lock: ``run.lock`` (pid, host, start time, command) keeps a second process out of a run directory; the
lock of a process that died on this host is taken over."""

from __future__ import annotations

import json
import os
import shlex
import socket
import sys
import tempfile
import time
from pathlib import Path

from physlearn.errors import InputError
from physlearn.userfiles import parse_json

LOCK_FILE = "run.lock"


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
