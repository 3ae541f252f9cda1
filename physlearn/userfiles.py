"""Reading a user's files (configs, trial specs, start states, reference data, metadata) with one-line errors.

Every reader of a file that a person wrote or could have damaged goes through here, so each failure class (a
missing or unreadable file, bytes that are not UTF-8, invalid JSON or YAML, NaN/Infinity in JSON, nesting too
deep to parse) becomes one :class:`InputError` naming the file, never a traceback.
"""

from __future__ import annotations

import json
import lzma
from pathlib import Path
from typing import Any

import yaml

from physlearn.errors import InputError


def read_bytes(path: str | Path, what: str = "file") -> bytes:
    """The bytes of ``path``; a missing, unreadable or non-file path raises :class:`InputError` naming it."""
    path = Path(path)
    try:
        return path.read_bytes()
    except FileNotFoundError:
        raise InputError(str(path), f"no such {what}") from None
    except IsADirectoryError:
        raise InputError(str(path), f"is a directory, not a {what}") from None
    except OSError as exc:
        raise InputError(str(path), f"cannot read: {exc.strerror}") from None


def read_text(path: str | Path, what: str = "file") -> str:
    """The UTF-8 text of ``path``, decompressed first if its name ends in ``.xz`` (the package's larger reference
    files); see :func:`read_bytes` for the errors, plus bytes that are not xz or not UTF-8."""
    data = read_bytes(path, what)
    if str(path).endswith(".xz"):
        try:
            data = lzma.decompress(data)
        except lzma.LZMAError as exc:
            raise InputError(str(path), f"is not xz-compressed data ({exc})") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(str(path), f"is not UTF-8 text (byte {exc.start})") from None


def _reject_constant(name: str) -> float:
    raise ValueError(f"{name} is not allowed")


def parse_json(text: str, where: str) -> Any:
    """Parse JSON ``text`` read from ``where``; bad JSON, NaN/Infinity or runaway nesting raise InputError."""
    try:
        return json.loads(text, parse_constant=_reject_constant)
    except json.JSONDecodeError as exc:
        raise InputError(where, f"invalid JSON at line {exc.lineno} column {exc.colno}: {exc.msg}") from None
    except RecursionError:
        raise InputError(where, "invalid JSON: nested too deeply") from None
    except ValueError as exc:
        raise InputError(where, f"invalid JSON: {exc} (numbers must be finite)") from None


def read_json(path: str | Path, what: str = "file") -> Any:
    """Parse a JSON file; errors as in :func:`read_text` and :func:`parse_json`."""
    return parse_json(read_text(path, what), str(path))


class _UniqueKeyLoader(yaml.SafeLoader):
    """The safe loader, refusing a mapping that gives one key twice (YAML would silently keep the last)."""

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            try:
                duplicate = key in seen
            except TypeError:  # an unhashable key: the base loader reports it
                break
            if duplicate:
                raise yaml.constructor.ConstructorError(None, None, f"duplicate key {key!r}", key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


def read_yaml(path: str | Path, what: str = "file") -> Any:
    """Parse a YAML file (safe loader, duplicate keys refused); errors as in :func:`read_text`, plus invalid YAML
    with its line."""
    text = read_text(path, what)
    try:
        return yaml.load(text, Loader=_UniqueKeyLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.constructor.ConstructorError as exc:
        if exc.problem and exc.problem.startswith("duplicate key"):
            raise InputError(str(path), f"{exc.problem} at line {exc.problem_mark.line + 1}") from None
        raise InputError(
            str(path), f"invalid YAML at line {exc.problem_mark.line + 1}" if exc.problem_mark else "invalid YAML"
        ) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        raise InputError(str(path), f"invalid YAML{where}") from None
    except RecursionError:
        raise InputError(str(path), "invalid YAML: nested too deeply") from None
