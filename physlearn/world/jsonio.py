"""Reading user JSON files with one-line errors."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from physlearn.errors import InputError
from physlearn.userfiles import read_text


def _reject_constant(name: str) -> float:
    raise ValueError(f"{name} is not allowed")


def read_json(path: str | Path) -> Any:
    """Parse a JSON file; a missing file, bad JSON or NaN/Infinity raises :class:`InputError`."""
    path = Path(path)
    text = read_text(path)
    try:
        return json.loads(text, parse_constant=_reject_constant)
    except json.JSONDecodeError as exc:
        raise InputError(str(path), f"invalid JSON at line {exc.lineno} column {exc.colno}: {exc.msg}") from None
    except ValueError as exc:
        raise InputError(str(path), f"invalid JSON: {exc} (numbers must be finite)") from None
