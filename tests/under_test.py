"""Which physlearn the tests exercise, and the checkout around them if there is one.

The tests import physlearn wherever Python finds it: the checkout (``PYTHONPATH`` or an editable install) or an
installed wheel (``scripts/check_wheel.sh`` runs a copy of ``tests/`` against one, from a temporary directory).
Subprocesses they start must import that same physlearn, whatever their working directory, so they get its parent
directory on ``PYTHONPATH`` (not the repository root, not the working directory). Tests of files that only a
checkout has (``pyproject.toml``, ``cluster/``, the source a wheel is built from) skip outside one, saying so.
"""

from __future__ import annotations

import os
import site
from pathlib import Path

import pytest

import physlearn

#: The directory physlearn is imported from: the checkout's root, or an environment's site-packages.
PACKAGE_PARENT = Path(physlearn.__file__).resolve().parents[1]
#: The repository these tests belong to (``pyproject.toml`` beside ``tests/``); None for a copy of ``tests/``.
_TESTS_PARENT = Path(__file__).resolve().parents[1]
CHECKOUT: Path | None = _TESTS_PARENT if (_TESTS_PARENT / "pyproject.toml").is_file() else None

needs_checkout = pytest.mark.skipif(
    CHECKOUT is None,
    reason=f"checks the checkout's own files (pyproject.toml, cluster/, the source): tests/ here is a copy, "
    f"physlearn comes from {PACKAGE_PARENT}",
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
