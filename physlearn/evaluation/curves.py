"""Learning curves and their file format: one :class:`Curve` record per (method, world, seed) unit.

A curve is a predictor's held-out test loss on one world against the frames of experience it has seen, evaluated
every few thousand frames; :class:`CurvePoint` is one evaluation. The active-learning trainer produces the columns
(``frames``, ``test_loss``, and the optional measures ``free_flight_loss``, ``contact_loss``,
``rollout_error_m`` with the ``oracle`` row), the comparison stores curves one per line in a JSON-lines file
(:func:`write_curves`, :func:`read_curves`), and the statistics and plots read them back. Every key the trainer
writes is a field of the record, so nothing converts curves by hand.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from physlearn.atomic import write_text
from physlearn.errors import InputError
from physlearn.userfiles import parse_json, read_text
from physlearn.world.setups import WorldSetup

_REQUIRED_KEYS = ("method", "world", "seed", "frames", "test_loss")
#: The ideal observer's columns (:mod:`physlearn.training.knowledge`): optional, one value per evaluation.
KNOWLEDGE_KEYS = ("entropy", "p_true", "force_accuracy", "mass_accuracy")
_OPTIONAL_KEYS = (
    "free_flight_loss",
    "contact_loss",
    "rollout_error_m",
    "oracle",
    "meta",
    *KNOWLEDGE_KEYS,
    "strategies",
    "identification",
)
#: The open-loop rollout horizons (frames) of the ``rollout_error_m`` column, as its keys.
ROLLOUT_HORIZONS = ("30", "60", "120")
#: Every optional measure column beside the test loss, by the name :meth:`Curve.measure` takes.
MEASURES = ("free_flight_loss", "contact_loss", *(f"rollout_error_m/{h}" for h in ROLLOUT_HORIZONS))


@dataclass(frozen=True)
class CurvePoint:
    """One evaluation of the predictor during active learning.

    Fields:
      frames: frames of experience the predictor had trained on when it was evaluated.
      test_loss: its weighted loss on the world's fixed sample of held-out test windows.
      free_flight_loss: its loss on the *free-flight* subset of that sample (no contact, nothing held), where only
        damping and the world's hidden pair forces change velocities; ``None`` when the sample has no such window.
    """

    frames: int
    test_loss: float
    free_flight_loss: float | None = None


@dataclass
class Curve:
    """One learning curve: a predictor's test loss on one world as it sees more experience.

    Stored one per line in a JSON lines file (see :func:`write_curves`), e.g.::

        {"method": "separate", "world": [0, 3, 0, 3, -3, 0, "B"], "seed": 0,
         "frames": [0, 5000, 10000], "test_loss": [0.31, 0.25, 0.22], "free_flight_loss": [0.1, 0.09, 0.08]}

    Fields:
      method: which experience fed the predictor (see :mod:`physlearn.methods`; any other name is carried along);
        ``"random"`` is the baseline others are paired with.
      world: the world setup ``[AB, AC, AD, BC, BD, CD, heavy]`` (strengths in {-3, 0, 3}, heavy one of A-D or
        "same"), kept in the canonical form of :meth:`WorldSetup.to_list`.
      seed: the run's random seed; a (world, seed) pair is one unit of the paired comparison, so the runner gives
        every method the same seeds.
      frames: frames of experience the predictor had seen at each evaluation, strictly increasing, normally starting
        at 0 (before any further training).
      test_loss: the predictor's loss on that world's held-out test windows at each evaluation (same length as
        ``frames``, finite).
      free_flight_loss: optional, the loss on the free-flight windows at each evaluation (same length, finite);
        ``None`` when absent. The trainer writes NaN at every point when the world's test sample has no free-flight
        window; such a column is read as absent.
      contact_loss: optional, the loss on the test windows with a puck-puck contact (same length, finite), where
        the world's masses matter most; ``None`` when absent or the sample has none.
      rollout_error_m: optional, open-loop rollout error in metres at each evaluation, keyed by horizon in frames
        (``"30"``, ``"60"``, ``"120"``; each a list as long as ``frames``): where forces and masses add up.
      oracle: optional, what our simulator with the world's true setup scores on the same test windows (one number
        per measure, e.g. ``{"test_loss": 0.0005, "contact_loss": ..., "rollout_error_m": {"30": ...}}``): the
        floor that says how much is left to learn.
      entropy, p_true, force_accuracy, mass_accuracy: optional knowledge columns (same length as ``frames``): the
        ideal observer's posterior entropy (nats), probability of the true setup, share of pair questions and
        whether the heavy-puck question is answered right, on the unit's followed worlds (means over them).
      strategies: optional, Bramley's codes of the followed worlds' control periods
        (:func:`physlearn.observer.strategies.tally`).
      meta: optional free-form JSON object (run name, wall time, ...) carried along unread; any other key is
        rejected so a misspelt field is an error rather than silently dropped.
    """

    method: str
    world: list[Any]
    seed: int
    frames: list[int]
    test_loss: list[float]
    free_flight_loss: list[float] | None = None
    contact_loss: list[float] | None = None
    rollout_error_m: dict[str, list[float]] | None = None
    oracle: dict[str, Any] | None = None
    meta: dict[str, Any] = field(default_factory=dict)
    entropy: list[float] | None = None
    p_true: list[float] | None = None
    force_accuracy: list[float] | None = None
    mass_accuracy: list[float] | None = None
    strategies: dict[str, Any] | None = None
    #: A conditioned predictor's world inferred online (:mod:`physlearn.training.world_identification`).
    identification: dict[str, Any] | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.method, str) or not self.method:
            raise InputError("method", f"must be a non-empty string, got {self.method!r}")
        self.world = WorldSetup.parse(self.world, "world").to_list()
        if isinstance(self.seed, bool) or not isinstance(self.seed, int):
            raise InputError("seed", f"must be an integer, got {self.seed!r}")
        self.frames = _frames_list(self.frames)
        self.test_loss = _loss_list(self.test_loss, len(self.frames), "test_loss")
        self.free_flight_loss = _optional_loss_list(self.free_flight_loss, len(self.frames), "free_flight_loss")
        self.contact_loss = _optional_loss_list(self.contact_loss, len(self.frames), "contact_loss")
        self.rollout_error_m = _optional_columns(self.rollout_error_m, len(self.frames), "rollout_error_m")
        if self.oracle is not None and not isinstance(self.oracle, dict):
            raise InputError("oracle", f"must be a JSON object, got {type(self.oracle).__name__}")
        if not isinstance(self.meta, dict):
            raise InputError("meta", f"must be a JSON object, got {type(self.meta).__name__}")
        for key in KNOWLEDGE_KEYS:
            setattr(self, key, _optional_loss_list(getattr(self, key), len(self.frames), key))
        for key in ("strategies", "identification"):
            value = getattr(self, key)
            if value is not None and not isinstance(value, dict):
                raise InputError(key, f"must be a JSON object, got {type(value).__name__}")

    @property
    def unit(self) -> tuple[str, int]:
        """The (world, seed) unit this curve belongs to, hashable (the world as compact JSON)."""
        return world_key(self.world), self.seed

    def points(self) -> list[CurvePoint]:
        """The evaluations as records."""
        free = self.free_flight_loss or [None] * len(self.frames)
        return [CurvePoint(f, loss, ff) for f, loss, ff in zip(self.frames, self.test_loss, free)]

    def free_flight(self) -> Curve | None:
        """The same curve measured on the free-flight windows, or ``None`` when it has none."""
        return self.measure("free_flight_loss")

    def column(self, name: str) -> list[float] | None:
        """A measure column by its :data:`MEASURES` name (``"rollout_error_m/60"`` is one horizon) or a knowledge
        column (:data:`KNOWLEDGE_KEYS`), or ``None`` when the curve lacks it."""
        if name.startswith("rollout_error_m/"):
            return None if self.rollout_error_m is None else self.rollout_error_m.get(name.split("/", 1)[1])
        if name not in MEASURES and name not in KNOWLEDGE_KEYS:
            raise KeyError(name)
        return getattr(self, name)

    def measure(self, name: str) -> Curve | None:
        """The same curve with ``test_loss`` replaced by the measure ``name`` (the other columns dropped), so every
        statistic of the test loss applies to it unchanged; ``None`` when the curve lacks that column."""
        values = self.column(name)
        if values is None:
            return None
        return replace(
            self, test_loss=list(values), free_flight_loss=None, contact_loss=None, rollout_error_m=None, oracle=None
        )

    def relative(self) -> Curve:
        """Every loss divided by the curve's first: every method of a unit starts from the same predictor in the
        same world, so this removes the (large) differences between worlds and leaves learning speed."""

        def scaled(values: list[float] | None) -> list[float] | None:
            return None if values is None else [v / values[0] for v in values]

        rollout = None if self.rollout_error_m is None else {h: scaled(v) for h, v in self.rollout_error_m.items()}
        return replace(
            self,
            test_loss=scaled(self.test_loss),
            free_flight_loss=scaled(self.free_flight_loss),
            contact_loss=scaled(self.contact_loss),
            rollout_error_m=rollout,
        )

    def to_dict(self) -> dict[str, Any]:
        data: dict[str, Any] = {key: getattr(self, key) for key in _REQUIRED_KEYS}
        for key in ("free_flight_loss", "contact_loss", "rollout_error_m", "oracle"):
            if getattr(self, key) is not None:
                data[key] = getattr(self, key)
        if self.meta:
            data["meta"] = self.meta
        for key in (*KNOWLEDGE_KEYS, "strategies", "identification"):
            if getattr(self, key) is not None:
                data[key] = getattr(self, key)
        return data

    @classmethod
    def from_dict(cls, data: Any) -> Curve:
        """Build from a parsed JSON object; problems raise :class:`InputError` naming the key."""
        if not isinstance(data, Mapping):
            raise InputError("", f"must be a JSON object, got {type(data).__name__}")
        for key in _REQUIRED_KEYS:
            if key not in data:
                raise InputError("", f'missing "{key}"')
        unknown = sorted(set(data) - set(_REQUIRED_KEYS) - set(_OPTIONAL_KEYS))
        if unknown:
            allowed = ", ".join(_REQUIRED_KEYS + _OPTIONAL_KEYS)
            raise InputError("", f'unknown key "{unknown[0]}" (allowed: {allowed})')
        return cls(**{key: data[key] for key in data})


def _frames_list(values: Any) -> list[int]:
    if not isinstance(values, (list, tuple)) or not values:
        raise InputError("frames", "must be a non-empty list of frame counts")
    frames = []
    for k, value in enumerate(values):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not float(value).is_integer() or value < 0:
            raise InputError(f"frames[{k}]", f"must be a whole number >= 0, got {value!r}")
        frames.append(int(value))
    if any(b <= a for a, b in zip(frames, frames[1:])):
        raise InputError("frames", "must be strictly increasing")
    return frames


def _loss_list(values: Any, length: int, name: str) -> list[float]:
    if not isinstance(values, (list, tuple)):
        raise InputError(name, "must be a list of numbers")
    if len(values) != length:
        raise InputError(name, f"must have as many entries as frames ({length}), got {len(values)}")
    for k, value in enumerate(values):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise InputError(f"{name}[{k}]", f"must be a finite number, got {value!r}")
    return [float(v) for v in values]


def _optional_loss_list(values: Any, length: int, name: str) -> list[float] | None:
    """An optional loss column; all entries missing (None or NaN, as the trainer writes them) is no column."""
    if values is None:
        return None
    if isinstance(values, (list, tuple)) and values and all(_missing(v) for v in values):
        return None
    return _loss_list(values, length, name)


def _optional_columns(values: Any, length: int, name: str) -> dict[str, list[float]] | None:
    """An optional object of loss-like columns keyed by name (the rollout horizons); empty or all-missing is none."""
    if values is None:
        return None
    if not isinstance(values, Mapping):
        raise InputError(name, f"must be a JSON object of columns, got {type(values).__name__}")
    columns = {str(k): _optional_loss_list(v, length, f"{name}.{k}") for k, v in values.items()}
    kept = {k: v for k, v in columns.items() if v is not None}
    return kept or None


def _missing(value: Any) -> bool:
    return value is None or (isinstance(value, float) and math.isnan(value))


def world_key(world: Sequence[Any]) -> str:
    """A world setup as compact JSON, e.g. ``[0,3,0,3,-3,0,"B"]``: a dict key and a label."""
    return json.dumps(list(world), separators=(",", ":"))


def curve_json(curve: Curve) -> str:
    """One curve as one line of JSON (no newline)."""
    return json.dumps(curve.to_dict(), allow_nan=False)


def write_curves(path: str | Path, curves: Iterable[Curve]) -> Path:
    """Write curves as JSON lines, atomically (a crash leaves any earlier file intact)."""
    return write_text(path, "".join(curve_json(curve) + "\n" for curve in curves))


def read_curves(path: str | Path) -> list[Curve]:
    """Read a JSON lines file of curves; blank lines are skipped.

    A bad line raises :class:`InputError` naming the file and the line, e.g.
    ``curves.jsonl line 3: missing "test_loss"``.
    """
    path = Path(path)
    lines = read_text(path).splitlines()
    return [parse_curve(line, f"{path} line {number}") for number, line in enumerate(lines, start=1) if line.strip()]


def parse_curve(text: str, where: str) -> Curve:
    """One curve from its JSON text; errors name ``where``."""
    data = parse_json(text, where)
    try:
        return Curve.from_dict(data)
    except InputError as exc:
        raise InputError(where, str(exc)) from None
