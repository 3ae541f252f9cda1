"""Typed configs: dataclasses with defaults and a one-line doc per field, loaded from YAML.

A config class is a (possibly nested) dataclass whose fields carry their doc and bounds in
``metadata``, made with :func:`option`. :func:`load_config` reads a YAML file, applies
``--set section.key=value`` overrides, and checks every key and value; anything wrong raises
:class:`~physlearn.errors.InputError` naming the key and what is allowed. A config class that moved keys into
sections names them in its ``MOVED_KEYS`` (old key -> new dotted key): files, saved configs and ``--set`` written
with the old keys load to the same values (:func:`upgrade_keys`). Two kinds of field are bounded by
name wherever they appear: seeds (``seed``, ``*_seed``: 0 .. 2**32 - 1) and thread counts (``threads``,
``*_threads``: at most :data:`MAX_THREADS`), unless their option states its own bounds. :func:`save_config`
writes the resolved config with every run.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import types
import typing
from collections.abc import Sequence
from pathlib import Path
from typing import Any, TypeVar

import yaml

from physlearn.atomic import write_text
from physlearn.errors import InputError
from physlearn.userfiles import read_yaml as read_yaml_file

T = TypeVar("T")

#: Integers beyond 64 bits cannot reach numpy or torch; such a value is a typo.
MAX_INT = 2**63 - 1
#: A field named ``seed`` or ``*_seed`` seeds numpy (SeedSequence refuses negative numbers) and torch: such
#: fields are checked against this range unless their option states its own bounds.
SEED_RANGE = (0, 2**32 - 1)
#: A field named ``threads`` or ``*_threads`` sets a thread count (torch's); more than this is a typo, not a
#: machine (100000 crashed the process), so it is the maximum unless the option states its own.
MAX_THREADS = 1024
#: Upper bounds on the budgets, where time grows with the value: far beyond any run this machine or a cluster makes
#: (the comparison's units are 24,000-200,000 frames, catch pre-training 800,000-5,000,000 actions), so an
#: accidental 2^70 or an extra digit run together is refused in one line instead of running for ever.
BUDGET_MAX_FRAMES = 10**10
BUDGET_MAX_ACTIONS = 10**11
BUDGET_MAX_EPOCHS = 100_000
BUDGET_MAX_SAMPLES = 10**9


def option(
    default: Any, doc: str, *, min: float | None = None, max: float | None = None, choices: Sequence[Any] | None = None
) -> Any:
    """A config field with its one-line doc and optional bounds or choices."""
    meta = {"doc": doc, "min": min, "max": max, "choices": tuple(choices) if choices is not None else None}
    if isinstance(default, (list, dict)) or dataclasses.is_dataclass(default):
        # Each instance gets its own copy of a mutable default, with the values given here.
        return dataclasses.field(default_factory=lambda d=default: copy.deepcopy(d), metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def _type_name(tp: Any) -> str:
    return getattr(tp, "__name__", str(tp))


def _coerce(value: Any, tp: Any, key: str) -> Any:
    """Check ``value`` against the annotation ``tp``; ints are accepted where floats are."""
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = typing.get_args(tp)
        if value is None and type(None) in args:
            return None
        errors = []
        for arg in args:
            if arg is type(None):
                continue
            try:
                return _coerce(value, arg, key)
            except InputError as exc:
                errors.append(exc.problem)
        raise InputError(key, errors[0] if errors else f"got {value!r}")
    if origin in (list, tuple):
        if not isinstance(value, (list, tuple)):
            raise InputError(key, f"must be a list, got {value!r}")
        (item_type, *_) = typing.get_args(tp) or (Any,)
        return [_coerce(v, item_type, f"{key}[{k}]") for k, v in enumerate(value)]
    if tp is Any:
        return value
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, dict):
            raise InputError(key, f"must be a mapping of {tp.__name__} fields, got {value!r}")
        return _build(tp, value, key)
    if tp is bool:
        if not isinstance(value, bool):
            raise InputError(key, f"must be true or false, got {value!r}")
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise InputError(key, f"must be an integer, got {value!r}")
        if not -MAX_INT <= value <= MAX_INT:
            raise InputError(key, f"{value} is too large (at most {MAX_INT})")
        return value
    if tp is float:
        if isinstance(value, str):
            # YAML 1.1 reads "1e-4" (no dot) as a string; take it as the number it spells.
            try:
                value = float(value)
            except ValueError:
                raise InputError(key, f"must be a number, got {value!r}") from None
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InputError(key, f"must be a number, got {value!r}")
        if not math.isfinite(value):
            raise InputError(key, f"must be finite, got {value!r}")
        return float(value)
    if tp is str:
        if not isinstance(value, str):
            raise InputError(key, f"must be a string, got {value!r}")
        return value
    raise InputError(key, f"unsupported type {_type_name(tp)}")


def _is_seed(field: dataclasses.Field) -> bool:
    return field.name == "seed" or field.name.endswith("_seed")


def _check_bounds(field: dataclasses.Field, value: Any, key: str) -> None:
    meta = field.metadata
    choices = meta.get("choices")
    if choices is not None and value not in choices:
        raise InputError(key, f"{value!r} is not one of {', '.join(map(repr, choices))}")
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        low, high = meta.get("min"), meta.get("max")
        if _is_seed(field) and isinstance(value, int):
            low = SEED_RANGE[0] if low is None else low
            high = SEED_RANGE[1] if high is None else high
        if (field.name == "threads" or field.name.endswith("_threads")) and high is None:
            high = MAX_THREADS
        if low is not None and value < low:
            raise InputError(key, f"{value!r} is below the minimum {low}")
        if high is not None and value > high:
            raise InputError(key, f"{value!r} is above the maximum {high}")


def _build(cls: type[T], values: dict, prefix: str = "") -> T:
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    for key in values:
        if key not in fields:
            allowed = ", ".join(sorted(fields))
            raise InputError(f"{prefix}.{key}" if prefix else str(key), f"unknown key (allowed: {allowed})")
    kwargs = {}
    for name, field in fields.items():
        if name not in values:
            continue
        key = f"{prefix}.{name}" if prefix else name
        raw = values[name]
        if (
            dataclasses.is_dataclass(hints[name])
            and isinstance(raw, dict)
            and field.default_factory is not dataclasses.MISSING
        ):
            # A partial section keeps this field's own defaults for the keys it does not set.
            raw = _merge(dataclasses.asdict(field.default_factory()), raw)
        value = _coerce(raw, hints[name], key)
        _check_bounds(field, value, key)
        kwargs[name] = value
    return cls(**kwargs)


def _merge(base: dict, update: dict) -> dict:
    out = dict(base)
    for key, value in update.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = value
    return out


#: The class attribute (a ``ClassVar``) in which a config class names its keys that moved: old key -> new dotted key.
MOVED_KEYS_ATTRIBUTE = "MOVED_KEYS"


def upgrade_keys(cls: type, values: Any, prefix: str = "") -> Any:
    """``values`` (a mapping of ``cls``'s keys, as a YAML file or a run's saved ``config.yaml`` holds them) with every
    key that moved (``cls.MOVED_KEYS``, in any nested section) written at its new place; a new mapping.

    So a config written before a class was composed of sections loads to the same values, and a stage that compares a
    run's saved config with the one asked for compares like with like. An old key given beside its new one with
    another value is refused (which one was meant is not known); ``prefix`` is the section's dotted path, for the
    message.
    """
    if not isinstance(values, dict) or not dataclasses.is_dataclass(cls):
        return values
    out = dict(values)
    for old, new in getattr(cls, MOVED_KEYS_ATTRIBUTE, {}).items():
        if old in out:
            _put(out, new, out.pop(old), prefix, old)
    hints = typing.get_type_hints(cls)
    for field in dataclasses.fields(cls):
        if field.name in out and dataclasses.is_dataclass(hints[field.name]):
            out[field.name] = upgrade_keys(hints[field.name], out[field.name], f"{prefix}{field.name}.")
    return out


def _put(values: dict, dotted: str, value: Any, prefix: str, old: str) -> None:
    """Write ``value`` (given as the old key ``old``) at ``dotted`` in ``values`` (the section at ``prefix``), making
    or copying the sections on the way; a value already there is kept only where it agrees."""
    *sections, last = dotted.split(".")
    cursor = values
    for part in sections:
        section = cursor.get(part)
        if section is None:
            section = {}
        elif not isinstance(section, dict):
            raise InputError(
                f"{prefix}{part}", f"must be a mapping of keys (its key {last!r} is also given as {old!r})"
            )
        section = dict(section)
        cursor[part] = section
        cursor = section
    if last in cursor and _disagree(cursor[last], value):
        raise InputError(
            f"{prefix}{old}",
            f"is the old name of {prefix}{dotted}, which is given too with another value; give one of them",
        )
    cursor[last] = (
        _merge(cursor[last], value) if isinstance(cursor.get(last), dict) and isinstance(value, dict) else value
    )


def _disagree(given: Any, value: Any) -> bool:
    """Whether two values given for one key differ somewhere (two sections only where both set a key)."""
    if isinstance(given, dict) and isinstance(value, dict):
        return any(_disagree(given[k], value[k]) for k in given.keys() & value.keys())
    return given != value


def parse_override(text: str) -> dict:
    """``section.key=value`` (value in YAML syntax) as a nested dict."""
    if "=" not in text:
        raise InputError("--set", f"{text!r} must look like key=value")
    dotted, raw = text.split("=", 1)
    if not dotted:
        raise InputError("--set", f"{text!r} has no key")
    if any(not part.strip() for part in dotted.split(".")):
        raise InputError("--set", f"key {dotted!r} has an empty part (write section.key, e.g. model.hidden)")
    try:
        value = yaml.safe_load(raw) if raw != "" else ""
    except yaml.YAMLError:
        value = raw
    nested: dict = {}
    cursor = nested
    parts = dotted.split(".")
    for part in parts[:-1]:
        cursor = cursor.setdefault(part, {})
    cursor[parts[-1]] = value
    return nested


def read_yaml(path: str | Path) -> dict:
    """A YAML mapping from ``path``; a missing file or bad YAML raises :class:`InputError`."""
    path = Path(path)
    data = read_yaml_file(path, "config file")
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise InputError(str(path), "must hold a YAML mapping of config keys")
    return data


def load_config(cls: type[T], path: str | Path | None = None, overrides: Sequence[str] = ()) -> T:
    """Defaults of ``cls``, updated from the YAML at ``path`` and then from ``overrides``."""
    values = upgrade_keys(cls, read_yaml(path)) if path is not None else {}
    for text in overrides:
        # Each source upgraded on its own, so an old key's override wins over the file's new key, as any later one.
        values = _merge(values, upgrade_keys(cls, parse_override(text)))
    return _build(cls, values)


def config_to_dict(config: Any) -> dict:
    return dataclasses.asdict(config)


def config_from_dict(cls: type[T], values: dict) -> T:
    """Rebuild a config saved with a run or a checkpoint (old keys upgraded), with the same checks."""
    return _build(cls, upgrade_keys(cls, values))


def save_config(config: Any, path: str | Path) -> None:
    """Write the resolved config as YAML (written whole to a temporary file, then renamed)."""
    write_text(path, yaml.safe_dump(config_to_dict(config), sort_keys=False))


def describe(cls: type, config: Any = None) -> list[str]:
    """One line per field, ``key (type, default): doc``, nested sections flattened; with ``config`` (an instance
    of ``cls``, as loaded), ``key = value (type, default): doc``: the values a run of it would use.

    A nested section's keys show the defaults of that field's own default instance (the values a config really
    starts from), not its class's: ``ActiveConfig.rqn.epsilon`` starts at 0.5 though ``EpsilonConfig()`` starts at 0.99.
    The keys are the ones ``--set KEY=VALUE`` takes.
    """
    return _describe_fields(cls, None, config)


def _field_default(field: dataclasses.Field) -> Any:
    if field.default is not dataclasses.MISSING:
        return field.default
    if field.default_factory is not dataclasses.MISSING:
        return field.default_factory()
    return dataclasses.MISSING


def _describe_fields(cls: type, defaults: Any, values: Any) -> list[str]:
    """:func:`describe`'s lines for ``cls``, with each field's default read from ``defaults`` where given and its
    value from ``values`` where given."""
    lines = []
    hints = typing.get_type_hints(cls)
    for field in dataclasses.fields(cls):
        tp = hints[field.name]
        default = getattr(defaults, field.name) if defaults is not None else _field_default(field)
        if dataclasses.is_dataclass(tp):
            section = default if dataclasses.is_dataclass(default) else None
            value = getattr(values, field.name) if values is not None else None
            lines.extend(f"{field.name}.{line}" for line in _describe_fields(tp, section, value))
            continue
        shown = "no default" if default is dataclasses.MISSING else f"default {default!r}"
        value = f" = {getattr(values, field.name)!r}" if values is not None else ""
        lines.append(f"{field.name}{value} ({_type_name(tp)}, {shown}): {field.metadata.get('doc', '')}")
    return lines
