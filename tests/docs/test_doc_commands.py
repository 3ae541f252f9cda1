"""The ``physlearn`` commands the README and the docs pages show are ones the CLI accepts as written: every command
line of their ``bash`` code blocks, and each command of the README's table of published results, is parsed by the
CLI's own parser (a misspelt subcommand, option or choice fails here, with the file and line). Nothing is run:
parsing checks the interface sentences, the Python code blocks run as tests of their own (pytest-markdown-docs),
and what the commands compute is tested where the commands are. And every code fence is one that both the docs
build and the docs tests read: mkdocs' superfences silently renders a fence with an unknown bare option
(```` ```python notest ````) as a paragraph of raw text, and --strict does not warn.
"""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest
from under_test import CHECKOUT, needs_checkout

from physlearn.cli.main import build_parser

pytestmark = needs_checkout

#: Pages whose commands are history, shown as they were typed then (some name options since renamed).
HISTORY = {"history.md"}
#: Shell words that join commands on one line.
SEPARATORS = {"&&", "||", "|", ";"}


def _documents() -> list[Path]:
    pages = sorted(p for p in (CHECKOUT / "docs").glob("*.md") if p.name not in HISTORY)
    return [CHECKOUT / "README.md", CHECKOUT / "cluster" / "README.md", *pages]


def _bash_lines(text: str) -> list[tuple[int, str]]:
    """(line number, command line) of the bash code blocks, continuation lines joined."""
    lines, block, start, joined = [], False, 0, ""
    for number, line in enumerate(text.splitlines(), 1):
        if line.lstrip().startswith("```"):
            block = line.strip() in ("```bash", "```sh", "```shell") if not block else False
            continue
        if not block:
            continue
        if not joined:
            start = number
        joined += line.strip()
        if joined.endswith("\\"):
            joined = joined[:-1] + " "
            continue
        lines.append((start, joined))
        joined = ""
    return lines


def _table_commands(text: str) -> list[tuple[int, str]]:
    """(line number, code span) of the README's results table: the spans of its command column."""
    found = []
    for number, line in enumerate(text.splitlines(), 1):
        cells = line.split("|")
        if line.startswith("|") and len(cells) > 2:
            found += [(number, span) for span in re.findall(r"`([^`]+)`", cells[2]) if span.startswith("physlearn ")]
    return found


def _physlearn_commands(line: str) -> list[list[str]]:
    """The argument lists of each ``physlearn ...`` (or ``python -m physlearn ...``) command in a shell line."""
    try:
        words = shlex.split(line, comments=True)
    except ValueError:  # an unclosed quote: not a command line
        return []
    commands, current = [], []
    for word in [*words, ";"]:
        if word in SEPARATORS:
            commands.append(current)
            current = []
        else:
            current.append(word)
    found = []
    for command in commands:  # the words after the first `physlearn` (after env settings, nice, python -m, --)
        starts = [i for i, word in enumerate(command) if word == "physlearn" or word.endswith("/bin/physlearn")]
        if starts:
            found.append(command[starts[0] + 1 :])
    return [args for args in found if args and "--help" not in args and "-h" not in args]


def _cases() -> list:
    cases = []
    for path in _documents():
        text = path.read_text()
        located = _bash_lines(text) + (_table_commands(text) if path.name == "README.md" else [])
        for number, line in located:
            for args in _physlearn_commands(line):
                where = f"{path.relative_to(CHECKOUT)}:{number}"
                cases.append(pytest.param(args, id=f"{where} physlearn {' '.join(args[:2])}"))
    return cases


CASES = _cases()


#: Fence openings both readers take: a language alone, or the superfences form with pytest-markdown-docs' notest.
FENCE = re.compile(r"```(\w*|\{\.python notest\})")


@pytest.mark.parametrize(
    "path", [*_documents(), *(CHECKOUT / "docs" / name for name in HISTORY)], ids=lambda p: str(p.relative_to(CHECKOUT))
)
def test_code_fences_render_and_are_read_by_the_docs_tests(path):
    fences = [line.strip() for line in path.read_text().splitlines() if line.lstrip().startswith("```")]
    assert [f for f in fences if not FENCE.fullmatch(f)] == []


@pytest.mark.parametrize("name", ["README.md", "cluster/README.md", "CHANGELOG.md"])
def test_relative_links_outside_the_site_lead_to_files(name):
    # the docs build checks the links of docs/; these files are read on the repository's web page instead
    path = CHECKOUT / name
    targets = re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", path.read_text())
    local = [t for t in targets if "://" not in t]
    assert local or name != "README.md"
    assert [t for t in local if not (path.parent / t).exists()] == []


def test_the_docs_show_commands_of_every_kind():
    # a parser for bash blocks that found nothing would pass every check below vacuously
    shown = {args[0] for args in (case.values[0] for case in CASES)}
    assert {"run", "experiment", "agent", "predictor", "data", "bench", "simulate", "render"} <= shown


@pytest.mark.parametrize("args", CASES)
def test_a_documented_command_parses(args):
    parser = build_parser()
    try:
        parser.parse_args(args)
    except SystemExit as exc:  # --print-config prints and exits 0 once its command line has parsed
        if exc.code not in (0, None):
            pytest.fail(f"physlearn {shlex.join(args)}: the CLI refuses it (exit {exc.code})")
