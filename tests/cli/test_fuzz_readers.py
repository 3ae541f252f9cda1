"""Fuzzing the readers of trial specs and configs through the CLI (in this process): whatever bytes, JSON or YAML
a user hands over, the command ends with status 0 or 2, at most two lines on stderr, no traceback, and no output
file when it fails. Hypothesis draws the inputs (seeded by its database and derandomised in CI); the example
counts keep the whole file to about 20-30 s on one core."""

import json
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from physlearn.cli.main import main
from physlearn.config_files import CONFIG_DIR

SPEC = {
    "setup": [3, 0, -3, 0, 0, 3, "A"],
    "start": {"pos": [[1, 1], [2, 2], [3, 3], [4, 1]], "vel": [[0, 0], [1, 0], [0, 1], [2, 2]]},
    "actions": [1, 1, 5, 0],
}
FUZZ = settings(
    max_examples=60,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)

scalars = (
    st.none() | st.booleans() | st.integers(min_value=-(2**80), max_value=2**80) | st.floats() | st.text(max_size=12)
)
trees = st.recursive(
    scalars,
    lambda children: st.lists(children, max_size=5) | st.dictionaries(st.text(max_size=8), children, max_size=5),
    max_leaves=20,
)


@st.composite
def mutated(draw, base):
    """``base`` with a few values (at random paths) replaced by random JSON trees or removed."""
    value = json.loads(json.dumps(base))
    for _ in range(draw(st.integers(1, 3))):
        node, path = value, []
        while isinstance(node, (dict, list)) and node and draw(st.booleans()):
            key = draw(st.sampled_from(sorted(node) if isinstance(node, dict) else list(range(len(node)))))
            path.append(key)
            node = node[key]
        if not path:
            value = draw(trees)
            continue
        parent = value
        for key in path[:-1]:
            parent = parent[key]
        if isinstance(parent, dict) and draw(st.booleans()):
            del parent[path[-1]]
        else:
            parent[path[-1]] = draw(trees)
    return value


def _payloads(base):
    as_json = st.one_of(mutated(base), trees, st.lists(mutated(base), min_size=1, max_size=3)).map(
        lambda v: json.dumps(v).encode()
    )
    return st.one_of(as_json, st.binary(max_size=200), as_json.map(lambda b: b[: max(1, len(b) // 2)]))


def _check(capsys, argv, out: Path) -> int:
    capsys.readouterr()
    status = main([str(a) for a in argv])
    captured = capsys.readouterr()
    assert status in (0, 2), captured.err
    assert len(captured.err.strip().splitlines()) <= 2, captured.err
    assert "Traceback" not in captured.err
    if status != 0:
        assert not out.exists(), f"{out} written by a failed command: {captured.err}"
    return status


@FUZZ
@given(payload=_payloads(SPEC), suffix=st.sampled_from([".npy", ".json"]))
def test_simulate_survives_any_spec_file(tmp_path, capsys, payload, suffix):
    spec, out = tmp_path / "spec.json", tmp_path / f"frames{suffix}"
    out.unlink(missing_ok=True)
    spec.write_bytes(payload)
    _check(capsys, ["simulate", spec, "--out", out], out)


DATA_KEYS = {
    "name": "x",
    "trials": 2,
    "frames_per_trial": 10,
    "interactive_fraction": 0.5,
    "no_force_fraction": 0.5,
    "setup": [],
    "exclude_setups": [],
    "seed": 3,
    "trials_per_shard": 1,
    "workers": 0,
}
PRETRAIN_KEYS = {
    "run_dir": "runs/x",
    "lr": 1.0e-4,
    "epochs": 1,
    "batch_size": 20,
    "model": {"kind": "additive", "hidden": 4},
    "seed": 0,
    "threads": 1,
    "checkpoint_steps": 5,
}


def _yaml_payloads(base):
    def dump(value):
        try:
            return yaml.safe_dump(value).encode()
        except yaml.YAMLError:
            return b"{"

    texts = st.one_of(
        mutated(base).map(dump), trees.map(dump), st.text(max_size=120).map(str.encode), st.binary(max_size=120)
    )
    dupes = mutated(base).map(lambda v: dump(v) + dump(v) if isinstance(v, dict) and v else dump(v))
    return st.one_of(texts, dupes)


@FUZZ
@given(payload=_yaml_payloads(DATA_KEYS))
def test_data_generate_survives_any_config_file(tmp_path, capsys, payload):
    config, out = tmp_path / "data.yaml", tmp_path / "set"
    config.write_bytes(payload)
    # Keep a valid config's set tiny and serial: these overrides win over the file (an invalid value still fails).
    small = ["--set", "trials=2", "--set", "frames_per_trial=10", "--set", "workers=0", "--set", "trials_per_shard=1"]
    if _check(capsys, ["data", "generate", "--config", config, "--out", out, *small, "--no-progress"], out) == 0:
        import shutil

        shutil.rmtree(out)


@FUZZ
@given(payload=_yaml_payloads(PRETRAIN_KEYS))
def test_predictor_pretrain_survives_any_config_file(tmp_path, capsys, payload, monkeypatch):
    monkeypatch.chdir(tmp_path)  # relative run_dir/data paths of the fuzzed config land here
    config = tmp_path / "pretrain.yaml"
    config.write_bytes(payload)
    before = {p for p in tmp_path.rglob("*")}
    # There is no data set here, so every config ends in exit 2, and nothing may have been written.
    assert _check(capsys, ["predictor", "pretrain", "--config", config, "--no-progress"], tmp_path / "runs") == 2
    assert {p for p in tmp_path.rglob("*")} == before


@FUZZ
@given(override=st.text(max_size=40))
def test_any_set_override_is_one_line(tmp_path, capsys, override):
    out = tmp_path / "set"
    _check(
        capsys,
        [
            "data",
            "generate",
            "--config",
            CONFIG_DIR / "data" / "test.yaml",
            "--out",
            out,
            "--set",
            override,
            "--set",
            "trials=0",
        ],
        out,
    )


if __name__ == "__main__":
    pytest.main([__file__, "-q"])
