"""ActiveConfig composed of its parts' configs (``loop``, ``rqn``): configs and run directories written with the old
top-level keys load to the same values, and a finished unit's old ``config.yaml`` is still its config."""

from __future__ import annotations

import pytest
import yaml

from physlearn.config import config_from_dict, config_to_dict, load_config, save_config
from physlearn.errors import InputError
from physlearn.experiments.config import CompareConfig
from physlearn.experiments.units import UnitStore
from physlearn.runs import CONFIG_FILE
from physlearn.training.active_config import MOVED_KEYS, ActiveConfig

#: The same settings in the shape configs had before the composition (flat) and in the composed shape.
OLD_FLAT = """
seed: 3
method: separate
serial: true
log_every: 100
log_every_s: 0.5
checkpoint_every: 7
checkpoint_every_s: 2.0
agent: {hidden: 10, target_update_every: 9}
epsilon: {start: 0.3}
replay_capacity: 5000
learn_start: 64
replay_ratio: 8.0
publish_every: 3
rollout: {workers: 2}
"""
COMPOSED = """
seed: 3
method: separate
loop: {serial: true, log_every: 100, log_every_s: 0.5, checkpoint_every: 7, checkpoint_every_s: 2.0}
rqn:
  agent: {hidden: 10, target_update_every: 9}
  epsilon: {start: 0.3}
  replay_capacity: 5000
  learn_start: 64
  replay_ratio: 8.0
  publish_every: 3
rollout: {workers: 2}
"""


def _write(tmp_path, name: str, text: str):
    path = tmp_path / name
    path.write_text(text)
    return path


def old_saved_config(config: ActiveConfig) -> dict:
    """``config`` as a run saved its ``config.yaml`` before the composition: the loop's and the RQN's keys at the
    top."""
    values = config_to_dict(config)
    return {**{k: v for k, v in values.items() if k not in ("loop", "rqn")}, **values["loop"], **values["rqn"]}


def test_an_old_flat_config_loads_to_the_same_values_as_the_composed_one(tmp_path):
    old = load_config(ActiveConfig, _write(tmp_path, "old.yaml", OLD_FLAT))
    new = load_config(ActiveConfig, _write(tmp_path, "new.yaml", COMPOSED))
    assert old == new
    assert old.loop.serial and old.loop.log_every == 100 and old.rqn.replay_ratio == 8.0
    assert old.rqn.agent.hidden == 10 and old.rqn.agent.lr == ActiveConfig().rqn.agent.lr  # a partial section
    assert old.rqn.epsilon.start == 0.3 and old.rqn.epsilon.floor == ActiveConfig().rqn.epsilon.floor
    # A run's saved config of the old shape, read back as a checkpoint's or a unit's config is.
    assert config_from_dict(ActiveConfig, old_saved_config(new)) == new


def test_every_moved_key_is_a_top_level_key_no_more_and_its_new_place_exists():
    values = config_to_dict(ActiveConfig())
    for old, new in MOVED_KEYS.items():
        assert old not in values
        section, key = new.split(".")
        assert key in values[section]


def test_old_keys_in_set_and_in_a_comparison_s_active_section(tmp_path):
    new_file = _write(tmp_path, "new.yaml", COMPOSED)
    # An old key's --set wins over the file's new key, as any later source does.
    assert not load_config(ActiveConfig, new_file, ["serial=false"]).loop.serial
    assert load_config(ActiveConfig, new_file, ["agent.hidden=12"]).rqn.agent.hidden == 12
    compare = load_config(CompareConfig, None, ["active.replay_ratio=51.2", "active.log_every_s=3"])
    assert compare.active.rqn.replay_ratio == 51.2 and compare.active.loop.log_every_s == 3.0


def test_an_old_key_beside_its_new_one_with_another_value_is_refused(tmp_path):
    both = _write(tmp_path, "both.yaml", "serial: true\nloop: {serial: false}\n")
    with pytest.raises(InputError, match="serial: is the old name of loop.serial"):
        load_config(ActiveConfig, both)
    same = _write(tmp_path, "same.yaml", "serial: true\nloop: {serial: true}\n")
    assert load_config(ActiveConfig, same).loop.serial
    # Two halves of one section agree: both kept. A comparison's active section names the key by its whole path.
    halves = _write(tmp_path, "halves.yaml", "agent: {hidden: 9}\nrqn: {agent: {lr: 0.01}}\n")
    assert (
        load_config(ActiveConfig, halves).rqn.agent.hidden == 9
        and load_config(ActiveConfig, halves).rqn.agent.lr == 0.01
    )
    nested = _write(tmp_path, "nested.yaml", "active: {agent: {hidden: 9}, rqn: {agent: {hidden: 8}}}\n")
    with pytest.raises(InputError, match=r"active\.agent: is the old name of active\.rqn\.agent"):
        load_config(CompareConfig, nested)


def test_a_finished_unit_s_old_config_yaml_is_the_same_config_and_a_changed_one_is_refused(tmp_path):
    unit = load_config(ActiveConfig, None, [f"run_dir={tmp_path / 'unit'}", "replay_ratio=8"])
    store = UnitStore(CompareConfig(run_dir=str(tmp_path)))
    (tmp_path / "unit").mkdir()
    saved = tmp_path / "unit" / CONFIG_FILE
    saved.write_text(yaml.safe_dump(old_saved_config(unit), sort_keys=False))
    store.check_config(unit)  # an unchanged config of the old shape: the same unit
    save_config(unit, saved)
    store.check_config(unit)  # and of the new shape
    changed = old_saved_config(unit) | {"replay_ratio": 4.0}
    saved.write_text(yaml.safe_dump(changed, sort_keys=False))
    with pytest.raises(InputError, match=r"rqn\.replay_ratio \(was 4\.0, asked 8\.0\)"):
        store.check_config(unit)
