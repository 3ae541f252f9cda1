"""Typed configs: partial sections keep their own defaults; errors name the key."""

from __future__ import annotations

import pickle
from dataclasses import dataclass

import pytest

from physlearn.config import load_config, option
from physlearn.errors import InputError


@dataclass
class Inner:
    kind: str = option("a", "a kind", choices=("a", "b"))
    rate: float = option(1.0, "a rate", min=0.0)


@dataclass
class Outer:
    inner: Inner = option(Inner(kind="b", rate=2.0), "a section whose default differs from the class's")
    count: int = option(3, "a count", min=1)


def test_a_partial_section_keeps_the_fields_own_defaults():
    config = load_config(Outer, None, ["inner.rate=5"])
    assert config.inner == Inner(kind="b", rate=5.0)
    assert load_config(Outer, None, []).inner == Inner(kind="b", rate=2.0)


def test_defaults_are_not_shared_between_instances():
    first, second = Outer(), Outer()
    first.inner.rate = 9.0
    assert second.inner.rate == 2.0


@pytest.mark.parametrize(
    "override, field, problem",
    [
        ("inner.kind=c", "inner.kind", "not one of"),
        ("inner.rate=-1", "inner.rate", "below the minimum"),
        ("count=2.5", "count", "must be an integer"),
        ("inner.speed=1", "inner.speed", "unknown key"),
    ],
)
def test_bad_values_name_the_key(override, field, problem):
    with pytest.raises(InputError) as err:
        load_config(Outer, None, [override])
    assert err.value.field == field and problem in err.value.problem


def test_yaml_1_1_exponent_strings_are_numbers():
    assert load_config(Outer, None, ["inner.rate=1e-4"]).inner.rate == 1e-4


def test_input_errors_survive_pickling():
    error = pickle.loads(pickle.dumps(InputError("a.b", "is bad")))
    assert (error.field, error.problem, str(error)) == ("a.b", "is bad", "a.b: is bad")
