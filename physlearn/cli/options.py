"""Arguments every config-driven command shares: ``--config``, ``--set``, ``--no-progress``, ``--overwrite``,
``--print-config``, and the config keys listed in ``--help`` (imported only when asked for, so start-up stays
light)."""

from __future__ import annotations

import argparse
import importlib
from typing import Any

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
) -> None:
    """``--config``, ``--set`` and ``--overwrite``, and ``--no-progress`` unless ``progress`` is False."""
    config_help += f"; a path, or a packaged config by name ({', '.join(packaged_configs())})"
    parser.add_argument("--config", type=resolve_config_path, default=default, required=required, help=config_help)
    add_overrides(parser, example)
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
    plain = parser.format_help

    def format_help() -> str:
        from physlearn.config import describe

        keys = describe(_config_class(config_class))
        return plain() + "\nconfig keys (--set KEY=VALUE):\n  " + "\n  ".join(keys) + "\n"

    parser.format_help = format_help


def add_print_config(parser: argparse.ArgumentParser, config_class: str) -> None:
    """``--print-config``: print the keys of ``config_class`` ("module:Class"), each with its type, default and doc
    (:func:`physlearn.config.describe`), and exit with status 0, like ``--help`` (the class is imported only then)."""

    class PrintConfig(argparse.Action):
        def __call__(self, parser, namespace, values, option_string=None):
            from physlearn.config import describe

            print("\n".join(describe(_config_class(config_class))))
            parser.exit(0)

    parser.add_argument("--print-config", action=PrintConfig, nargs=0, help="list the config keys and exit")
