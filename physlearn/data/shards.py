"""Trial sets on disk: compressed numpy shards plus a JSON manifest, written byte-deterministically.

A set directory holds ``manifest.json`` and ``shard_00000.npz``, ... Each shard stores
``frames`` (n, T, 22) float32 and ``interactive``/``forces`` (n,) bool. ``np.savez_compressed``
stamps each zip member with the current time, so the same data would give different bytes; shards
are written here with :mod:`zipfile` directly, with a fixed timestamp, so the same seed gives the
same bytes (and the same sha256 in the manifest). ``np.load`` reads them as usual.

Loading checks everything a user could get wrong: a missing manifest or shard, a shard whose
sha256 does not match the manifest, a shard numpy cannot read, shapes that disagree with the
manifest, manifest fields of the wrong type, a shard entry naming a file outside the set, frames that
are not finite (NaN or Inf) or that no world makes (:mod:`physlearn.world.frame_checks`), a partial
set (``partial.json`` without a manifest: generation was interrupted). Each raises
:class:`~physlearn.errors.InputError` naming the file.
"""

from __future__ import annotations

import hashlib
import io
import json
import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from physlearn.atomic import write_bytes
from physlearn.errors import InputError
from physlearn.userfiles import read_bytes, read_json
from physlearn.world.frame_checks import check_frame_values
from physlearn.world.layout import FRAME_SIZE

MANIFEST = "manifest.json"
#: A set being generated (or interrupted): its config and the shards finished so far; see physlearn.data.generate.
PARTIAL = "partial.json"
PARTIAL_FORMAT = "physlearn.trials.partial"
FORMAT = "physlearn.trials"
FORMAT_VERSION = 1
_ZIP_EPOCH = (1980, 1, 1, 0, 0, 0)
SHARD_KEYS = ("frames", "interactive", "forces")


def shard_name(index: int) -> str:
    return f"shard_{index:05d}.npz"


def shard_bytes(arrays: dict[str, np.ndarray]) -> bytes:
    """An ``.npz`` (deflate-compressed) of ``arrays`` whose bytes depend only on the arrays."""
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for name in sorted(arrays):
            member = io.BytesIO()
            np.lib.format.write_array(member, np.ascontiguousarray(arrays[name]), allow_pickle=False)
            info = zipfile.ZipInfo(f"{name}.npy", date_time=_ZIP_EPOCH)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            archive.writestr(info, member.getvalue(), compresslevel=6)
    return buffer.getvalue()


def sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def write_manifest(directory: Path, manifest: dict[str, Any]) -> None:
    write_bytes(directory / MANIFEST, (json.dumps(manifest, indent=1, sort_keys=True) + "\n").encode())


def write_partial(directory: Path, config: dict[str, Any], shards: dict[int, dict[str, Any]]) -> None:
    """Record a set in progress: its config and each finished shard's sha256, size and counts."""
    record = {"format": PARTIAL_FORMAT, "config": config, "shards": {str(k): v for k, v in sorted(shards.items())}}
    write_bytes(directory / PARTIAL, (json.dumps(record, indent=1, sort_keys=True) + "\n").encode())


def read_partial(directory: Path) -> dict[str, Any]:
    """The record of a partial set, with shard indices as ints; a damaged record is an InputError."""
    path = directory / PARTIAL
    record = read_json(path, "partial-set record")
    shards = record.get("shards") if isinstance(record, dict) else None
    if (
        not isinstance(record, dict)
        or record.get("format") != PARTIAL_FORMAT
        or not isinstance(record.get("config"), dict)
        or not isinstance(shards, dict)
    ):
        raise InputError(str(path), "is not a physlearn partial-set record; delete the folder and generate again")
    out = {}
    for key, entry in shards.items():
        if not key.isdigit() or not isinstance(entry, dict) or not isinstance(entry.get("sha256"), str):
            raise InputError(str(path), f"shard entry {key!r} is damaged; delete the folder and generate again")
        out[int(key)] = entry
    return {"config": record["config"], "shards": out}


def _is_count(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value >= 0


def read_manifest(directory: str | Path) -> dict[str, Any]:
    directory = Path(directory)
    path = directory / MANIFEST
    if not directory.is_dir():
        raise InputError(str(directory), "no such data set directory")
    if not path.exists():
        if (directory / PARTIAL).exists():
            done = len(read_partial(directory)["shards"])
            raise InputError(
                str(directory),
                f"is a partial trial set ({done} shards finished, generation was interrupted): "
                "run the same `physlearn data generate` again to finish it",
            )
        raise InputError(str(path), "missing: not a physlearn trial set (run `physlearn data generate`)")
    manifest = read_json(path, "manifest")
    if not isinstance(manifest, dict) or manifest.get("format") != FORMAT:
        raise InputError(str(path), f"is not a physlearn trial manifest (format must be {FORMAT!r})")
    for key in ("shards", "trials", "frames_per_trial"):
        if key not in manifest:
            raise InputError(str(path), f"has no {key!r} entry")
    for key in ("trials", "frames_per_trial"):
        if not _is_count(manifest[key]):
            raise InputError(str(path), f"{key!r} must be a non-negative integer, got {manifest[key]!r}")
    if not isinstance(manifest["shards"], list):
        raise InputError(str(path), f"'shards' must be a list, got {type(manifest['shards']).__name__}")
    for k, entry in enumerate(manifest["shards"]):
        where = f"shards[{k}]"
        if not isinstance(entry, dict):
            raise InputError(str(path), f"{where} must be an object, got {entry!r}")
        name = entry.get("file")
        if not isinstance(name, str) or not name or Path(name).name != name or name in (".", ".."):
            raise InputError(str(path), f"{where}.file must name a file inside the set, got {name!r}")
        if not _is_count(entry.get("trials")):
            raise InputError(str(path), f"{where}.trials must be a non-negative integer, got {entry.get('trials')!r}")
        if not isinstance(entry.get("sha256"), str):
            raise InputError(str(path), f"{where}.sha256 must be a string, got {entry.get('sha256')!r}")
    return manifest


@dataclass
class TrialSet:
    """A loaded set: ``frames`` (N, T, 22) float32, per-trial flags and the manifest."""

    frames: np.ndarray
    interactive: np.ndarray
    forces: np.ndarray
    manifest: dict[str, Any]
    directory: Path

    @property
    def n_trials(self) -> int:
        return self.frames.shape[0]

    @property
    def n_frames(self) -> int:
        return self.frames.shape[1]


def _read_shard(path: Path, entry: dict[str, Any], frames_per_trial: int, verify: bool) -> dict[str, np.ndarray]:
    if not path.exists():
        raise InputError(str(path), "shard is missing (listed in the manifest)")
    data = read_bytes(path, "shard")
    if verify and sha256(data) != entry.get("sha256"):
        raise InputError(str(path), "checksum does not match the manifest (shard changed or corrupt)")
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as npz:
            arrays = {key: npz[key] for key in SHARD_KEYS}
    except (zipfile.BadZipFile, KeyError, ValueError, OSError, EOFError, zlib.error) as exc:
        raise InputError(str(path), f"is not a readable trial shard ({type(exc).__name__})") from None
    n = entry.get("trials")
    frames = arrays["frames"]
    if not np.issubdtype(frames.dtype, np.floating):
        raise InputError(str(path), f"frames must be floating point, got {frames.dtype}")
    if frames.ndim != 3 or frames.shape[0] != n or frames.shape[1] != frames_per_trial or frames.shape[2] != FRAME_SIZE:
        raise InputError(
            str(path), f"frames have shape {frames.shape}, manifest says ({n}, {frames_per_trial}, {FRAME_SIZE})"
        )
    for key in ("interactive", "forces"):
        if arrays[key].shape != (n,):
            raise InputError(str(path), f"{key} has shape {arrays[key].shape}, manifest says ({n},)")
    finite = np.isfinite(frames)
    if not finite.all():
        trial, frame, column = np.argwhere(~finite)[0]
        raise InputError(
            str(path), f"frames hold NaN or infinite values (first at trial {trial}, frame {frame}, column {column})"
        )
    check_frame_values(frames, f"{path}: trial")
    return arrays


def load_trials(directory: str | Path, verify: bool = True) -> TrialSet:
    """Read a whole set into memory (1000 trials of 1800 frames: 158 MB as float32)."""
    directory = Path(directory)
    manifest = read_manifest(directory)
    frames_per_trial = int(manifest["frames_per_trial"])
    parts = []
    for entry in manifest["shards"]:
        parts.append(_read_shard(directory / entry["file"], entry, frames_per_trial, verify))
    if not parts:
        raise InputError(str(directory / MANIFEST), "lists no shards")
    frames = np.concatenate([p["frames"] for p in parts]).astype(np.float32, copy=False)
    if frames.shape[0] != manifest["trials"]:
        raise InputError(
            str(directory / MANIFEST), f"says {manifest['trials']} trials, its shards hold {frames.shape[0]}"
        )
    return TrialSet(
        frames=frames,
        interactive=np.concatenate([p["interactive"] for p in parts]).astype(bool),
        forces=np.concatenate([p["forces"] for p in parts]).astype(bool),
        manifest=manifest,
        directory=directory,
    )
