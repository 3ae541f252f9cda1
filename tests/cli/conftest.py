"""Shared setup of the CLI tests: trial sets made by ``physlearn data generate`` run in this process."""

from __future__ import annotations

from pathlib import Path

import pytest

from physlearn.cli.main import main


@pytest.fixture(scope="session")
def generate_set():
    """``generate_set(config, out, *options)``: run ``physlearn data generate --config CONFIG --out OUT OPTIONS``
    in this process, check it succeeded and return ``out``; the inputs other CLI tests break or compare with."""

    def generate(config: str | Path, out: Path, *options: str) -> Path:
        assert main(["data", "generate", "--config", str(config), "--out", str(out), *options]) == 0
        return out

    return generate
