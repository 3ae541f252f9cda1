"""``--print-config`` prints the config a command would really run with: its defaults, then ``--config``, then
``--set``, every key with its value (the nested sections' defaults are their own instances', as a run starts from)."""

from __future__ import annotations

import dataclasses
import typing

import pytest

from physlearn.cli.helptext import plain
from physlearn.cli.main import main
from physlearn.config import describe, load_config
from physlearn.config_files import resolve_config_path
from physlearn.data.generate import DataConfig
from physlearn.experiments.config import CompareConfig
from physlearn.experiments.figure_6_3 import Figure63Config
from physlearn.judge.config import JudgeConfig
from physlearn.training.active_config import ActiveConfig
from physlearn.training.catch import CatchConfig
from physlearn.training.pretrain_predictor import PretrainConfig

#: Each config-driven command, the config class it loads, and the packaged config it starts from without --config.
COMMANDS = [
    (["data", "generate"], DataConfig, None),
    (["predictor", "pretrain"], PretrainConfig, "predictor"),
    (["agent", "pretrain-catch"], CatchConfig, None),
    (["train", "separate"], ActiveConfig, None),
    (["experiment", "compare"], CompareConfig, "compare"),
    (["experiment", "figure-6-3"], Figure63Config, None),
    (["experiment", "judge"], JudgeConfig, "judge"),
    (["run"], CompareConfig, "run"),
    (["bench", "concurrent"], CompareConfig, "compare"),
]


def printed(capsys, *argv: str) -> dict[str, str]:
    """``key -> the line it printed`` for ``physlearn ARGV --print-config`` (which must exit 0)."""
    assert main([*argv, "--print-config"]) == 0
    return {line.split(" ", 1)[0]: line for line in capsys.readouterr().out.splitlines()}


@pytest.mark.parametrize("command, config_class, default", COMMANDS)
def test_print_config_prints_the_config_a_run_would_load_and_exits_0(capsys, command, config_class, default):
    overrides = ["method=separate"] if command[0] == "train" else []
    config = load_config(config_class, resolve_config_path(default) if default else None, overrides)
    assert list(printed(capsys, *command).values()) == [plain(line) for line in describe(config_class, config)]


def int_keys(config_class) -> list[str]:
    hints = typing.get_type_hints(config_class)
    return [f.name for f in dataclasses.fields(config_class) if hints[f.name] is int]


@pytest.mark.parametrize("command, config_class, default", COMMANDS)
def test_print_config_applies_config_then_set(capsys, tmp_path, command, config_class, default):
    """A key from the file shows the file's value; a key in both shows --set's (the later wins)."""
    first, second = int_keys(config_class)[:2]
    config = tmp_path / "mine.yaml"
    config.write_text(f"{first}: 20\n{second}: 30\n")
    lines = printed(capsys, *command, "--config", str(config), "--set", f"{second}=40")
    assert lines[first].startswith(f"{first} = 20 (int, default ")
    assert lines[second].startswith(f"{second} = 40 (int, default ")


def test_print_config_reaches_nested_keys_and_shows_their_own_defaults(capsys):
    """The comparison's active section composes the RQN trainer's config with other defaults; a --set of the key's
    old top-level path (before the composition) sets the same value."""
    run_yaml = str(resolve_config_path("run"))
    lines = printed(capsys, "experiment", "compare", "--config", run_yaml, "--set", "active.epsilon.start=0.3")
    start, every = CompareConfig().active.rqn.epsilon.start, CompareConfig().active.rqn.agent.target_update_every
    assert (start, every) == (0.5, 50)
    assert lines["active.rqn.epsilon.start"].startswith(f"active.rqn.epsilon.start = 0.3 (float, default {start!r})")
    run = load_config(CompareConfig, resolve_config_path("run"))
    assert lines["methods"].startswith(f"methods = {run.methods!r} (")
    assert lines["active.rqn.agent.target_update_every"].startswith(
        f"active.rqn.agent.target_update_every = {run.active.rqn.agent.target_update_every!r} (int, default {every!r})"
    )


def test_print_config_with_a_bad_set_is_the_one_line_error(capsys):
    assert main(["run", "--print-config", "--set", "worlds=many"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("physlearn run: error: worlds") and err.count("\n") == 1


def test_a_bench_that_reads_no_config_refuses_config_options(capsys):
    assert main(["bench", "sim", "--print-config"]) == 2
    assert "bench sim reads no config" in capsys.readouterr().err
    assert main(["bench", "sim", "--set", "worlds=2"]) == 2
    assert "physlearn bench: error: --set: bench sim reads no config" in capsys.readouterr().err
