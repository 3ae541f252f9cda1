"""Comparison units across nodes: a Ray head with no CPUs for tasks and a second Ray node on this machine, each
with its own working directory; the units can only run on the second node, and every result must land on the
driver, whose re-run then finds them all finished (nothing runs or is rewritten again)."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from _argv import TINY_UNIT, set_args
from under_test import subprocess_env

TINY_COMPARISON = [
    "run_dir=cmp",  # relative: meaningless on a node whose working directory differs
    "pretrain.predictor_checkpoint=start/predictor.pt",
    "worlds=2",
    "seeds=1",
    "methods=[random, passive]",
    "parallel_units=2",
    "video_actions=0",
    "active.knowledge.hypotheses=0",  # compare defaults to configs/compare.yaml, which scores the observer's knowledge
    *TINY_UNIT,
]


def compare(driver: Path, env: dict) -> subprocess.CompletedProcess:
    command = [sys.executable, "-m", "physlearn", "experiment", "compare", "--no-progress", *set_args(TINY_COMPARISON)]
    return subprocess.run(
        command, capture_output=True, text=True, env=env, cwd=driver, timeout=600, start_new_session=True
    )


@pytest.mark.ray_cluster
def test_units_run_on_another_node_and_their_results_land_on_the_driver(two_nodes, predictor_checkpoint, tmp_path):
    driver, node = tmp_path / "driver", two_nodes.node_dirs[0]
    (driver / "start").mkdir(parents=True)
    for suffix in (".pt", ".json"):
        shutil.copy(Path(predictor_checkpoint).with_suffix(suffix), driver / "start" / f"predictor{suffix}")
    env = subprocess_env({**two_nodes.env, "RAY_ADDRESS": two_nodes.gcs_address})

    first = compare(driver, env)
    assert first.returncode == 0, first.stderr[-3000:]
    units = sorted((driver / "cmp" / "units").glob("*/*"))
    assert len(units) == 4
    for unit in units:
        assert (unit / "checkpoints" / "latest.pt").exists() and (unit / "summary.json").exists()
        assert any(unit.glob("events.out.tfevents*"))
    assert (driver / "cmp" / "report.md").exists()
    assert not any(node.iterdir()), "a unit wrote into the second node's working directory"
    curves = sorted((driver / "cmp" / "units").glob("*/*/curve.json"))
    stamps = [p.stat().st_mtime_ns for p in curves]

    again = compare(driver, env)  # everything is finished on the driver: no unit runs again
    assert again.returncode == 0, again.stderr[-3000:]
    assert [p.stat().st_mtime_ns for p in curves] == stamps
