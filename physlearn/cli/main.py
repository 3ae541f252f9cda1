"""``physlearn``: one command, one subcommand per job.

Each subcommand lives in its own module under :mod:`physlearn.cli` with a ``register(subparsers)``
function that adds its parser and sets ``handler``. Bad input anywhere (an
:class:`~physlearn.errors.InputError`) ends in one line on stderr and exit status 2. ``--print-config`` on a
config-driven command runs :func:`physlearn.cli.options.print_config` instead of its handler.
"""

from __future__ import annotations

import argparse
import errno
import importlib
import importlib.metadata
import importlib.util
import os
import signal
import sys

from physlearn.cli.helptext import plain
from physlearn.cli.options import print_config
from physlearn.errors import InputError
from physlearn.runs import Stopped, StopSignal, begin_command

#: Subcommand modules, in the order ``--help`` lists them.
COMMAND_MODULES = (
    "run",
    "simulate",
    "render",
    "fidelity",
    "observe",
    "data",
    "predictor",
    "agent",
    "train",
    "experiment",
    "experimenter",
    "bench",
)

EXIT_BAD_INPUT = 2
#: A job stopped by SIGINT/SIGTERM after saving its work (a last checkpoint, the finished shards) exits 0 with a
#: line saying so; re-running the same command (with ``--resume`` for a run directory) continues it.
EXIT_STOPPED = 0
#: Ctrl-C pressed twice (the second interrupt while the job was saving): it ends at once.
EXIT_INTERRUPTED = 130

#: Operating-system errors that come from a path the user gave (an output under a file, in a read-only
#: folder, a directory where a file is wanted): bad input, not a crash.
_PATH_ERRNOS = {
    errno.EACCES,
    errno.EPERM,
    errno.ENOENT,
    errno.ENOTDIR,
    errno.EISDIR,
    errno.EROFS,
    errno.ENAMETOOLONG,
    errno.EEXIST,
}


#: A full disk or quota: the output that could not be written is named, and the command can be run again.
_FULL_ERRNOS = {errno.ENOSPC, errno.EDQUOT}


class _Parser(argparse.ArgumentParser):
    """argparse whose usage errors are one line (``physlearn CMD: error: ...``) and exit status 2, and whose help is
    plain text: the docstrings it is made of lose their reST markup (:func:`~physlearn.cli.helptext.plain`), before
    argparse wraps them where it can (descriptions, epilogs, arguments' help), and in the whole help after."""

    def __init__(self, *args, **kwargs):
        for text in ("description", "epilog"):
            if kwargs.get(text):
                kwargs[text] = plain(kwargs[text])
        super().__init__(*args, **kwargs)

    def add_argument(self, *args, **kwargs):  # noqa: D102 - argparse's hook
        if kwargs.get("help"):
            kwargs["help"] = plain(kwargs["help"])
        return super().add_argument(*args, **kwargs)

    def format_help(self) -> str:  # noqa: D102 - argparse's hook
        return plain(super().format_help())

    def error(self, message: str):  # noqa: D102 - argparse's hook
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="physlearn", description="Learning the physics of a pucks world through curious interaction.")
    parser.add_argument("--version", action="version", version=f"%(prog)s {version()}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    subparsers.required = True
    for name in COMMAND_MODULES:
        module_name = f"physlearn.cli.{name}"
        if importlib.util.find_spec(module_name) is None:
            continue
        importlib.import_module(module_name).register(subparsers)
    return parser


def version() -> str:
    """The installed distribution's version (pyproject.toml's, through the package metadata)."""
    try:
        return importlib.metadata.version("physlearn")
    except importlib.metadata.PackageNotFoundError:  # imported from a source tree that was never installed
        return "unknown (not installed)"


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # a usage error (one line, status 2) or --help (0): a status, also in-process
        return exc.code if isinstance(exc.code, int) else EXIT_BAD_INPUT
    handler = print_config if getattr(args, "print_config", False) else args.handler
    try:
        begin_command()
        return int(handler(args) or 0)
    except InputError as exc:
        print(f"physlearn {args.command}: error: {_one_line(str(exc))}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except (Stopped, StopSignal) as exc:
        print(f"physlearn {args.command}: stopped: {_one_line(str(exc))}", file=sys.stderr)
        return EXIT_STOPPED
    except OSError as exc:
        # The safety net behind the explicit path checks: an output path the system refuses is bad input, and a
        # full disk is named with the file it could not write (what was written before stays: every file is
        # written whole). An error naming no file is an internal one: its traceback is kept (exit status 1).
        if exc.filename is None:
            raise
        if exc.errno in _FULL_ERRNOS:
            print(
                f"physlearn {args.command}: error: {exc.filename}: {exc.strerror}; the files written before are "
                "kept: free space and run the same command again (with --resume for a run directory)",
                file=sys.stderr,
            )
            return EXIT_BAD_INPUT
        if exc.errno not in _PATH_ERRNOS:
            raise
        print(f"physlearn {args.command}: error: {exc.filename}: {exc.strerror}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print(f"physlearn {args.command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


def entry() -> int:
    """The ``physlearn`` process: a signal is a clean stop from its first moment, and one during exit ends it at once.

    :func:`main` alone (run in-process by tests) leaves the caller's handlers as they were. Here SIGINT/SIGTERM
    first stop the command with one ``stopped:`` line and exit 0 (:func:`physlearn.runs.stop_on_signals`: without
    it a signal during the imports killed the process with 143), job loops then turn them into their stop flag, and
    once :func:`main` returned (interpreter and Ray shutting down) a signal exits 130 at once, instead of a
    KeyboardInterrupt raised in an atexit callback.
    """
    from physlearn.jobs import survive_a_vanishing_working_dir
    from physlearn.runs import stop_on_signals

    stop_on_signals()
    try:
        survive_a_vanishing_working_dir()
        status = main()
    except (Stopped, StopSignal) as exc:  # a signal before main's own handling began (argument parsing, imports)
        print(f"physlearn: stopped: {_one_line(str(exc))}", file=sys.stderr)
        status = EXIT_STOPPED
    sys.stdout.flush()
    sys.stderr.flush()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, _exit_interrupted)
    return status


def _exit_interrupted(signum, frame):
    os._exit(EXIT_INTERRUPTED)


def _one_line(text: str) -> str:
    """Messages quote user text (a key, a path); a newline in it must not break the one-line promise."""
    return " ".join(text.splitlines())


if __name__ == "__main__":
    sys.exit(entry())
