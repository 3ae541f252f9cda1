"""Typed configs: partial sections keep their own defaults; errors name the key."""

from __future__ import annotations

import pickle
import re
from dataclasses import dataclass

import pytest

from physlearn import config as config_module
from physlearn.cli.main import main
from physlearn.config import describe, load_config, option, read_yaml
from physlearn.errors import InputError
from physlearn.training.active_config import ActiveConfig
from physlearn.training.pretrain_predictor import PretrainConfig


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


@dataclass
class SeededInner:
    world_seed: int = option(0, "a seed")
    io_threads: int = option(1, "threads", min=1)


@dataclass
class SeededOuter:
    seed: int = option(0, "a seed")
    threads: int = option(1, "threads", min=1)
    count: int = option(1, "anything")
    inner: SeededInner = option(SeededInner(), "a section")


@pytest.mark.parametrize(
    "override, message",
    [
        ("seed=-1", "seed: -1 is below the minimum 0"),
        ("inner.world_seed=4294967296", "inner.world_seed: 4294967296 is above the maximum 4294967295"),
        ("threads=100000", "threads: 100000 is above the maximum 1024"),
        ("inner.io_threads=5000", "inner.io_threads: 5000 is above the maximum 1024"),
        (f"count={2**64}", "too large"),
        (".count=1", "empty part"),
    ],
)
def test_seeds_thread_counts_and_huge_integers_are_bounded_wherever_they_appear(override, message):
    assert load_config(SeededOuter, None, ["seed=4294967295", "threads=1024", "inner.world_seed=0"]).seed == 2**32 - 1
    with pytest.raises(InputError, match=re.escape(message)):
        load_config(SeededOuter, None, [override])


def test_duplicate_yaml_keys_are_refused(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("a: 1\nb:\n  c: 2\n  c: 3\n")
    with pytest.raises(InputError, match=r"duplicate key 'c' at line 4"):
        read_yaml(path)


@dataclass
class Base:
    inner: Inner = option(Inner(), "the class's own section")


@dataclass
class Redeclared(Base):
    inner: Inner = option(Inner(kind="b", rate=2.0), "a subclass's section with other defaults")


def test_describe_shows_the_defaults_a_redeclared_section_really_starts_from():
    assert "inner.rate (float, default 1.0): a rate" in describe(Base)
    lines = describe(Redeclared)
    assert "inner.kind (str, default 'b'): a kind" in lines
    assert "inner.rate (float, default 2.0): a rate" in lines
    assert f"inner.rate (float, default {load_config(Redeclared).inner.rate!r}): a rate" in lines


def test_print_config_of_active_learning_shows_its_own_epsilon_and_target_copy_defaults():
    config = ActiveConfig()
    lines = describe(ActiveConfig)
    assert config.rqn.epsilon.start == 0.5 and config.rqn.agent.target_update_every == 50
    assert any(line.startswith("rqn.epsilon.start (float, default 0.5)") for line in lines)
    assert any(line.startswith("rqn.agent.target_update_every (int, default 50)") for line in lines)


def test_one_thread_maximum_bounds_the_predictor_config_and_its_cli(monkeypatch, capsys):
    """physlearn.config.MAX_THREADS is the one maximum: lowering it lowers both the config's and the CLI's."""
    monkeypatch.setattr(config_module, "MAX_THREADS", 4)
    assert load_config(PretrainConfig, None, ["threads=4"]).threads == 4
    with pytest.raises(InputError, match="above the maximum 4"):
        load_config(PretrainConfig, None, ["threads=5"])
    assert main(["predictor", "evaluate", "none.pt", "--data", "none", "--threads", "5"]) == 2
    assert "--threads: 5 is above the maximum 4" in capsys.readouterr().err
