"""Checkpoints: a ``.pt`` of tensors written first, a ``.json`` manifest (config, counters, the ``.pt``'s sha256)
last, each atomically; :func:`load_checkpoint` refuses a pair that does not match, a file that is not one, and NaN
or Inf weights, with one :class:`~physlearn.errors.InputError` naming the file."""

from __future__ import annotations

import hashlib
import io
import json
import pickle
import zipfile
from pathlib import Path
from typing import Any

from physlearn.atomic import atomic_output, write_text
from physlearn.errors import InputError
from physlearn.runs.signals import saving
from physlearn.userfiles import read_bytes, read_json

#: The checkpoint metadata key holding the sha256 of its ``.pt`` (the pair's consistency check).
TENSORS_SHA256 = "tensors_sha256"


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
