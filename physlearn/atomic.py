"""Writing output files atomically: to a unique temporary name beside the target, renamed when complete.

A crash, a bad input found late or Ctrl-C then leaves whatever was at the target untouched (nothing already
written is lost), and two processes writing the same target never share a temporary file. This is the one
place in physlearn that writes a file in place of another: reports, plots, videos, configs, checkpoints,
data shards and manifests all go through it.
"""

from __future__ import annotations

import io
import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np


def _default_mode() -> int:
    """The permissions an ordinary ``open(path, "w")`` would give (mkstemp makes files 0600)."""
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


@contextmanager
def atomic_output(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path with ``path``'s suffix in the same folder; on success rename it to ``path``.

    The folder is created if needed. On any exception the temporary file is removed and the target is untouched.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temp_name = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
    os.close(handle)
    temp = Path(temp_name)
    try:
        yield temp
        os.chmod(temp, _default_mode())
        os.replace(temp, path)
    except OSError as exc:
        temp.unlink(missing_ok=True)
        if exc.filename is None and exc.errno is not None:
            # A failed write (a full disk) names no file: name the output, so the one-line error can.
            raise OSError(exc.errno, exc.strerror or os.strerror(exc.errno), str(path)) from exc
        raise
    except BaseException:
        temp.unlink(missing_ok=True)
        raise


def write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; returns ``path``."""
    with atomic_output(path) as temp:
        temp.write_bytes(data)
    return Path(path)


def write_npy(path: str | Path, array: np.ndarray) -> Path:
    """Write ``array`` to ``path`` atomically as a ``.npy`` file (``np.load`` reads it back); returns ``path``."""
    buffer = io.BytesIO()
    np.save(buffer, array)
    return write_bytes(path, buffer.getvalue())


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically; returns ``path``."""
    return write_bytes(path, text.encode("utf-8"))
