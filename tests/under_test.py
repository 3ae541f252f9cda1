"""Which physlearn the tests exercise, and the checkout around them if there is one.

The tests import physlearn wherever Python finds it: the checkout (``PYTHONPATH`` or an editable install) or an
installed wheel (``scripts/check_wheel.sh`` runs a copy of ``tests/`` against one, from a temporary directory).
Subprocesses they start must import that same physlearn, whatever their working directory, so they get its parent
directory on ``PYTHONPATH`` (not the repository root, not the working directory). Tests of files that only a
checkout has (``pyproject.toml``, ``cluster/``, the source a wheel is built from) read them from the checkout around
``tests/`` or, for a copy of ``tests/``, from the source tree that ``PHYSLEARN_CHECKOUT`` names (the wheel check
points it at the copy of the source its wheel was built from); with neither they skip, saying so.
"""

from __future__ import annotations

import os
import site
import subprocess
import sys
from pathlib import Path

import pytest

import physlearn

#: The directory physlearn is imported from: the checkout's root, or an environment's site-packages.
PACKAGE_PARENT = Path(physlearn.__file__).resolve().parents[1]
#: The directory that holds ``tests/``: the checkout's root, or wherever a copy of ``tests/`` was put.
TESTS_PARENT = Path(__file__).resolve().parents[1]
#: Names the source tree whose files the checkout-only tests read when ``tests/`` is a copy outside any checkout.
CHECKOUT_VARIABLE = "PHYSLEARN_CHECKOUT"


def _checkout() -> Path | None:
    """The repository these tests belong to (``pyproject.toml`` beside ``tests/``), else the source tree that
    :data:`CHECKOUT_VARIABLE` names, else None. A variable that names no source tree stops the run in one line."""
    if (TESTS_PARENT / "pyproject.toml").is_file():
        return TESTS_PARENT
    named = os.environ.get(CHECKOUT_VARIABLE)
    if not named:
        return None
    source = Path(named).resolve()
    if not (source / "pyproject.toml").is_file():
        raise pytest.UsageError(f"{CHECKOUT_VARIABLE}={named}: no pyproject.toml there, so not a physlearn source tree")
    return source


CHECKOUT: Path | None = _checkout()

needs_checkout = pytest.mark.skipif(
    CHECKOUT is None,
    reason=f"checks the checkout's own files (pyproject.toml, cluster/, the source): tests/ here is a copy and "
    f"{CHECKOUT_VARIABLE} names no source tree; physlearn comes from {PACKAGE_PARENT}",
)


def _is_site_dir(directory: Path) -> bool:
    sites = [*site.getsitepackages(), site.getusersitepackages()]
    return any(Path(s).resolve() == directory for s in sites if Path(s).is_dir())


def subprocess_env(base: dict[str, str] | None = None) -> dict[str, str]:
    """``base`` (default: this process's environment) with the tests' physlearn first on ``PYTHONPATH``.

    An installed physlearn (in this interpreter's site-packages) needs nothing added: a site directory on
    ``PYTHONPATH`` would come before the standard library.
    """
    env = dict(os.environ if base is None else base)
    if not _is_site_dir(PACKAGE_PARENT):
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(PACKAGE_PARENT), env.get("PYTHONPATH")]))
    return env


def start_physlearn(cwd, *args: str, env_extra: dict[str, str] | None = None) -> subprocess.Popen:
    """A real ``python -m physlearn ARGS`` process in ``cwd``, its output captured as text: for the tests that
    signal it, race it against another writer, or watch it wait."""
    return subprocess.Popen(
        [sys.executable, "-m", "physlearn", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**subprocess_env(), **(env_extra or {})},
        cwd=cwd,
    )
