"""Arguments every config-driven command shares: ``--config``, ``--set``, ``--no-progress``, ``--overwrite`` (where a
command starts a run over an old one), ``--print-config``, and the config keys listed in ``--help`` (imported only
when asked for, so start-up stays light)."""

from __future__ import annotations

import argparse
import importlib
from collections.abc import Callable
from typing import Any

from physlearn.cli.helptext import plain
from physlearn.config_files import packaged_configs, resolve_config_path


def add_overrides(parser: argparse.ArgumentParser, example: str) -> None:
    """``--set KEY=VALUE`` (repeatable), collected in ``args.overrides``."""
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help=f"override a config key, e.g. --set {example} (repeatable)",
    )


def add_config_options(
    parser: argparse.ArgumentParser,
    *,
    config_help: str,
    example: str,
    default: str | None = None,
    required: bool = False,
    progress: bool = True,
    overwrite: bool = True,
) -> None:
    """``--config`` and ``--set``; ``--overwrite`` unless ``overwrite`` is False (a staged job that resumes what it
    finds has no run to start again); ``--no-progress`` unless ``progress`` is False."""
    config_help += f"; a path, or a packaged config by name ({', '.join(packaged_configs())})"
    parser.add_argument("--config", type=resolve_config_path, default=default, required=required, help=config_help)
    add_overrides(parser, example)
    if overwrite:
        add_overwrite(parser)
    if progress:
        parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def add_overwrite(parser: argparse.ArgumentParser) -> None:
    """``--overwrite``: the explicit consent to start again where a finished or stopped run (or data set) lies.

    Without it (or ``--resume``) an output that already holds work is refused (:func:`physlearn.runs.prepare_run`).
    """
    parser.add_argument(
        "--overwrite",
        action="store_true",
        help="start again in an output that already holds a run (its checkpoints, metrics and events are removed)",
    )


def _config_class(config_class: str) -> Any:
    """The class ``config_class`` ("module:Class") names, imported only when a command asks for its keys."""
    module, name = config_class.split(":")
    return getattr(importlib.import_module(module), name)


def add_config_keys_to_help(parser: argparse.ArgumentParser, config_class: str) -> None:
    """Append the keys of ``config_class`` ("module:Class") to ``--help``, importing it only then."""
    plain_help = parser.format_help

    def format_help() -> str:
        from physlearn.config import describe

        keys = [plain(line) for line in describe(_config_class(config_class))]
        return plain_help() + "\nconfig keys (--set KEY=VALUE):\n  " + "\n  ".join(keys) + "\n"

    parser.format_help = format_help


#: What ``--print-config`` prints: a command's config as its run would load it, from the parsed arguments.
ConfigLoader = Callable[[argparse.Namespace], Any]


def add_print_config(parser: argparse.ArgumentParser, load: ConfigLoader) -> None:
    """``--print-config``: print the config ``load`` builds from the parsed arguments (``--config`` and ``--set``
    applied, the same function the command's run calls), each key with its value, type, default and doc, and exit
    with status 0. :func:`physlearn.cli.main.main` runs it after parsing, so a bad ``--config`` or ``--set`` is the
    usual one-line error."""
    parser.add_argument(
        "--print-config",
        action="store_true",
        help="print the config this command would run with (--config and --set applied): every key with its "
        "value, type, default and doc; then exit",
    )
    parser.set_defaults(load_config=load)


def print_config(args: argparse.Namespace) -> int:
    """The ``--print-config`` handler: one line per key, ``key = value (type, default): doc``."""
    from physlearn.config import describe

    config = args.load_config(args)
    print("\n".join(plain(line) for line in describe(type(config), config)))
    return 0
