"""A copy of ``tests/`` outside any checkout (what ``scripts/check_wheel.sh`` runs): the checkout-only tests skip,
unless ``PHYSLEARN_CHECKOUT`` names a source tree, which they then read; a variable naming no source tree stops the
run in one line."""

from __future__ import annotations

import shutil
import subprocess
import sys

from under_test import CHECKOUT, CHECKOUT_VARIABLE, TESTS_PARENT, needs_checkout, subprocess_env

pytestmark = needs_checkout  # copies tests/ and points the copy at the source tree

#: A checkout-only test module that reads the checkout's files and runs in about a second.
RECIPES = "tests/cluster/test_recipes.py"


def _pytest_on_a_copy(tmp_path, checkout_variable: str | None) -> subprocess.CompletedProcess:
    shutil.copytree(TESTS_PARENT / "tests", tmp_path / "tests", ignore=shutil.ignore_patterns("__pycache__"))
    env = {k: v for k, v in subprocess_env().items() if k != CHECKOUT_VARIABLE}
    if checkout_variable is not None:
        env[CHECKOUT_VARIABLE] = checkout_variable
    command = [sys.executable, "-m", "pytest", "-q", "-rs", "-p", "no:cacheprovider", RECIPES]
    return subprocess.run(command, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=240)


def test_a_copy_of_the_tests_skips_the_checkout_only_ones(tmp_path):
    done = _pytest_on_a_copy(tmp_path, None)
    assert done.returncode == 0, done.stdout[-2000:]
    assert " skipped" in done.stdout and " passed" not in done.stdout, done.stdout[-2000:]


def test_a_copy_of_the_tests_runs_them_on_the_source_tree_the_variable_names(tmp_path):
    done = _pytest_on_a_copy(tmp_path, str(CHECKOUT))
    assert done.returncode == 0, done.stdout[-2000:]
    assert " passed" in done.stdout and "skipped" not in done.stdout, done.stdout[-2000:]


def test_a_variable_that_names_no_source_tree_stops_the_run_in_one_line(tmp_path):
    done = _pytest_on_a_copy(tmp_path, str(tmp_path / "nowhere"))
    assert done.returncode != 0
    assert f"{CHECKOUT_VARIABLE}={tmp_path / 'nowhere'}: no pyproject.toml there" in done.stdout + done.stderr
    assert "Traceback" not in done.stdout + done.stderr
