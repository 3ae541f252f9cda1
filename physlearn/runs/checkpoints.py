"""Checkpoints: a ``.pt`` of tensors and a ``.json`` manifest (config, counters, the ``.pt``'s sha256), each written
atomically; :func:`load_checkpoint` refuses a pair that does not match, a file that is not one, and NaN or Inf
weights, with one :class:`~physlearn.errors.InputError` naming the file.

**No kill leaves a name without a checkpoint.** Runs save under a fixed name (``latest``), replacing both files,
and two renames cannot be one step. So the manifest is written first and keeps, under :data:`REPLACES`, the
metadata of the ``.pt`` it is about to replace (the entry that ``.pt`` matches now); the new ``.pt`` is renamed
into place last. A kill (SIGKILL, power loss) at any point leaves one of three states, and each loads:

1. before the manifest's rename: the old pair, untouched;
2. between the renames: the new manifest beside the old ``.pt``, which matches its :data:`REPLACES` entry, so
   :func:`load_checkpoint` and :meth:`~physlearn.runs.Run.latest_checkpoint` give the old checkpoint whole (tensors
   and the metadata they were saved with; the run repeats the steps since that save);
3. after the ``.pt``'s rename: the new pair.

Loading only reads (it renames nothing, so it cannot race a writer), ``name.pt`` exists exactly when a complete
checkpoint of that name does (a first save killed before its ``.pt`` leaves only a manifest, which nothing loads),
and there is no third file to clear. A ``.pt`` that matches no entry of its manifest (a hand-edited, torn or
mixed-up pair) is still refused as before. The price: a save hashes the ``.pt`` it replaces (one read).
"""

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
#: The manifest key holding the metadata of the ``.pt`` a save is replacing (see the module docstring).
REPLACES = "replaces"


def save_checkpoint(path: str | Path, tensors: dict[str, Any], meta: dict[str, Any]) -> Path:
    """Atomically write ``path.json`` (the manifest: the new ``.pt``'s sha256, and the metadata of the ``.pt`` it
    replaces), then ``path.pt``; a kill at any point leaves a checkpoint that loads (see the module docstring).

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
    manifest = {**meta, TENSORS_SHA256: hashlib.sha256(data).hexdigest()}
    replaced = _current_meta(pt, js)
    if replaced is not None:
        manifest[REPLACES] = replaced
    write_text(js, json.dumps(manifest, indent=2, default=_json_default))
    with atomic_output(pt) as temp:
        temp.write_bytes(data)
    return pt


def _current_meta(pt: Path, js: Path) -> dict[str, Any] | None:
    """The metadata the ``.pt`` at ``pt`` now loads with (None without a consistent checkpoint there)."""
    if not pt.exists():
        return None
    try:
        manifest = json.loads(js.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, RecursionError):
        return None
    return matching_meta(pt, manifest)


def saved_files(directory: Path, suffix: str) -> list[Path]:
    """The ``*suffix`` files in ``directory`` that a save finished: not the temporaries a killed save leaves
    (:func:`~physlearn.atomic.atomic_output` names them ``.<name>.<random><suffix>``)."""
    return sorted(path for path in directory.glob(f"*{suffix}") if not path.name.startswith("."))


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


def manifest_entries(manifest: Any) -> list[dict[str, Any]]:
    """The metadata a checkpoint manifest holds: its own, then the :data:`REPLACES` entry if it has one."""
    if not isinstance(manifest, dict):
        return []
    own = {key: value for key, value in manifest.items() if key != REPLACES}
    replaced = manifest.get(REPLACES)
    return [own, replaced] if isinstance(replaced, dict) else [own]


def matching_meta(pt: Path, manifest: Any, data: bytes | None = None) -> dict[str, Any] | None:
    """The metadata of ``manifest`` that ``pt`` (or its bytes ``data``) was saved with: the manifest's own, or, after a
    kill between a save's two renames, the :data:`REPLACES` entry of the ``.pt`` still in place; None if neither."""
    return next((meta for meta in manifest_entries(manifest) if _pair_matches(pt, meta, data)), None)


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


def checkpoint_files(path: str | Path) -> tuple[Path, Path]:
    """The ``.pt`` and the ``.json`` of the checkpoint ``path`` names (with its ``.pt`` suffix or none)."""
    given = Path(path)
    pt = given if given.suffix == ".pt" else given.with_suffix(".pt")
    return pt, pt.with_suffix(".json")


def checkpoint_sha256(path: str | Path) -> str:
    """The sha256 of a checkpoint's two files, its ``.pt`` then its manifest: what it holds, the tensors and the
    metadata a loader builds from (an agent's action mode, its counters). A missing file raises
    :class:`InputError`."""
    digest = hashlib.sha256()
    for file in checkpoint_files(path):
        digest.update(read_bytes(file, "checkpoint"))
    return digest.hexdigest()


def load_checkpoint(path: str | Path) -> tuple[dict[str, Any], dict[str, Any]]:
    """Read a checkpoint written by :func:`save_checkpoint`: (tensors, meta).

    A missing file, a file that is not a checkpoint, a missing or corrupt JSON, a ``.pt`` that is not the
    one its JSON was written with, or NaN/Inf in any weight raises :class:`InputError` naming the file.
    """
    import torch  # see save_checkpoint: only where checkpoints are touched

    given = Path(path)
    pt, js = checkpoint_files(given)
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
    meta = matching_meta(pt, meta, data)
    if meta is None:
        raise InputError(
            str(pt), f"does not match its metadata {js.name} (a save was interrupted); use an earlier checkpoint"
        )
    bad = _non_finite_tensor(tensors)
    if bad:
        raise InputError(str(pt), f"holds NaN or infinite values in {bad}")
    return tensors, meta
