"""What a new user reads first: ``--version``, every subcommand's ``--help`` in plain text naming every method, the
defaults the help promises, and no option a command would ignore."""

from __future__ import annotations

import argparse
import re
from collections.abc import Iterator

import pytest

from physlearn.cli.main import build_parser, main
from physlearn.cli.run import RUN_CONFIG
from physlearn.config import read_yaml
from physlearn.config_files import resolve_config_path
from physlearn.methods import METHOD_SPECS, METHODS

#: reST inline markup the help must not show: ``literal``, `interpreted`, :role:`target`.
RAW_MARKUP = re.compile(r"``|`[^`\n]+`|:(?:mod|class|func|meth|data|attr|ref|doc):")


def subparsers(
    parser: argparse.ArgumentParser, path: tuple[str, ...] = ()
) -> Iterator[tuple[tuple[str, ...], argparse.ArgumentParser]]:
    """Every parser under ``parser``, with the words that reach it."""
    yield path, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from subparsers(sub, (*path, name))


PARSERS = dict(subparsers(build_parser()))


def help_of(capsys, words: tuple[str, ...]) -> str:
    assert main([*words, "--help"]) == 0
    return capsys.readouterr().out


def test_the_walk_reaches_every_command():
    assert {("run",), ("train",), ("experiment", "compare"), ("agent", "evaluate-catch"), ("bench",)} <= set(PARSERS)


@pytest.mark.parametrize("words", list(PARSERS), ids=lambda words: " ".join(words) or "physlearn")
def test_help_is_plain_text_citing_no_readme_section(capsys, words):
    text = help_of(capsys, words)
    assert text.startswith("usage: physlearn")
    assert not RAW_MARKUP.findall(text), RAW_MARKUP.findall(text)
    assert "README" not in text  # the README is a summary now: help cites nothing, or a docs page


def summary_of(command: str) -> str:
    """The one-line summary ``physlearn --help`` lists ``command`` with."""
    action = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return next(choice.help for choice in action._choices_actions if choice.dest == command)


def test_train_names_every_method_it_accepts(capsys):
    text = help_of(capsys, ("train",))
    for name in METHODS:  # the experimenter's rows are trained elsewhere (physlearn experimenter)
        assert f"  {name}: {METHOD_SPECS[name].doc.split()[0]}" in text
        assert name in summary_of("train")


def test_run_help_names_the_methods_the_main_job_runs():
    methods = read_yaml(resolve_config_path(RUN_CONFIG))["methods"]
    assert ", ".join(methods) in summary_of("run") and "three" not in summary_of("run")


def test_version_prints_the_package_version_and_exits_0(capsys):
    from importlib.metadata import version

    assert main(["--version"]) == 0
    assert capsys.readouterr().out == f"physlearn {version('physlearn')}\n"


def test_compare_defaults_to_the_packaged_compare_config():
    args = build_parser().parse_args(["experiment", "compare"])
    assert args.config == resolve_config_path("compare")
    assert args.config.endswith("configs/compare.yaml")


def test_bench_has_no_overwrite_option(capsys):
    """A bench writes no run to start again: --overwrite would be accepted and do nothing. (The staged jobs, run,
    experiment compare and figure-6-3, do take it: it removes every stage first, docs/reliability.md.)"""
    assert main(["bench", "sim", "--overwrite"]) == 2
    assert "unrecognized arguments: --overwrite" in capsys.readouterr().err
