"""``--config`` finds a packaged config by name from any directory, and leaves real paths and unknown names alone."""

from __future__ import annotations

from pathlib import Path

import pytest
from under_test import CHECKOUT

import physlearn
from physlearn.config_files import CONFIG_DIR, packaged_configs, resolve_config_path
from physlearn.paths import BOX2D_TRAJECTORIES, DISSERTATION_WORLD_SETUPS, REFERENCE_DIR


@pytest.mark.parametrize("name", ["catch", "catch.yaml", "configs/catch.yaml"])
def test_a_name_or_the_readme_path_finds_the_packaged_config_from_elsewhere(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert Path(resolve_config_path(name)) == CONFIG_DIR / "catch.yaml"


def test_nested_names_and_the_list_of_names():
    assert Path(resolve_config_path("data/train")) == CONFIG_DIR / "data" / "train.yaml"
    names = packaged_configs()
    assert {"catch", "compare", "predictor", "data/train", "data/test"} <= set(names)
    assert names == sorted(names)


def test_an_existing_path_wins_over_a_packaged_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "catch").write_text("total_actions: 10\n")
    assert resolve_config_path("catch") == "catch"


@pytest.mark.parametrize(
    "name", ["no_such_config", "configs/nope.yaml", "../configs/catch.yaml", "/nonexistent/catch.yaml", ""]
)
def test_anything_else_is_returned_as_typed(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert resolve_config_path(name) == name


def test_packaged_configs_and_reference_data_are_inside_the_package():
    package = Path(physlearn.__file__).resolve().parent
    assert CONFIG_DIR.parent == package and REFERENCE_DIR.parent == package
    assert BOX2D_TRAJECTORIES.is_file() and DISSERTATION_WORLD_SETUPS.is_file()
    if CHECKOUT is not None:  # the packaged configs are the checkout's configs/
        configs = CHECKOUT / "configs"
        in_checkout = {str(p.relative_to(configs).with_suffix("")) for p in configs.rglob("*.yaml")}
        assert set(packaged_configs()) == in_checkout


def test_a_directory_of_a_packaged_name_does_not_hide_it(tmp_path, monkeypatch):
    """The README's layout puts the test set in ./data/test: ``--config data/test`` still means the packaged config."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "data" / "test").mkdir(parents=True)
    assert Path(resolve_config_path("data/test")) == CONFIG_DIR / "data" / "test.yaml"
