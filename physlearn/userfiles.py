"""Reading a user's file with one-line errors (a missing file, an unreadable one)."""

from __future__ import annotations

from pathlib import Path

from physlearn.errors import InputError


def read_text(path: str | Path, what: str = "file") -> str:
    """The text of ``path``; a missing or unreadable file raises :class:`InputError` naming it."""
    path = Path(path)
    try:
        return path.read_text()
    except FileNotFoundError:
        raise InputError(str(path), f"no such {what}") from None
    except OSError as exc:
        raise InputError(str(path), f"cannot read: {exc.strerror}") from None
