"""A comparison unit runs from bytes (no path of the driver's), sends everything back, and resumes from the driver."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from _argv import TINY_UNIT

from physlearn.config import load_config
from physlearn.experiments.config import CompareConfig
from physlearn.experiments.units import CheckpointBytes, UnitStore, run_unit, unit_configs


class Stop:
    """A stop flag that is already set, as Ctrl-C would leave it."""

    def __bool__(self) -> bool:
        return True


@pytest.fixture
def unit_setup(tmp_path, predictor_checkpoint):
    """A one-unit comparison (random agent, serial workers) whose predictor checkpoint is then moved away."""
    config = load_config(
        CompareConfig,
        None,
        [
            f"run_dir={tmp_path / 'cmp'}",
            "serial=true",
            "parallel_units=1",
            "worlds=1",
            "seeds=1",
            "methods=[random]",
            *TINY_UNIT,
        ],
    )
    (tmp_path / "driver_only").mkdir()
    for suffix in (".pt", ".json"):
        shutil.copy(Path(predictor_checkpoint).with_suffix(suffix), tmp_path / "driver_only" / f"predictor{suffix}")
    original = str(tmp_path / "driver_only" / "predictor.pt")
    predictor = CheckpointBytes.read(original)
    (unit,) = unit_configs(config, [[0, 3, 0, 3, -3, 0, "B"]], original, "")
    shutil.rmtree(tmp_path / "driver_only")  # the node running the unit has no such path
    return config, unit, predictor


def test_a_unit_needs_no_driver_path_and_returns_its_files_with_hparams(unit_setup):
    config, unit, predictor = unit_setup
    store = UnitStore(config)
    task = store.task(unit, "random/world00_seed0", predictor, None)
    assert str(config.root) not in repr(task.config) and task.config["predictor"]["checkpoint"] == ""
    result = run_unit(task)
    assert result.finished and result.curve.frames[-1] >= 600 and result.curve.method == "random"
    assert {"checkpoints/latest.pt", "checkpoints/latest.json", "metrics.jsonl"} <= set(result.files)
    events = [data for name, data in result.files.items() if "tfevents" in name]
    assert events and any(b"_hparams_/session_start_info" in data for data in events)
    assert not any(name.startswith("world_test") for name in result.files)
    assert store.finished(unit) is None
    store.write(unit, result)
    assert store.finished(unit) == result.curve
    assert (config.root / "units" / "random" / "world00_seed0" / "checkpoints" / "latest.pt").exists()


def test_a_stopped_unit_is_filed_unfinished_and_resumes_from_the_driver(unit_setup):
    config, unit, predictor = unit_setup
    store = UnitStore(config)
    first = run_unit(store.task(unit, "random/world00_seed0", predictor, None), stop=Stop())
    assert not first.finished and "checkpoints/latest.pt" in first.files
    store.write(unit, first)
    assert store.finished(unit) is None
    task = store.task(unit, "random/world00_seed0", predictor, None)
    assert task.files["checkpoints/latest.pt"] == first.files["checkpoints/latest.pt"]
    second = run_unit(task)
    assert second.finished
    assert second.curve.frames[: len(first.curve.frames)] == first.curve.frames
    assert second.curve.test_loss[: len(first.curve.test_loss)] == first.curve.test_loss
