"""Fuzzing the readers of trial specs and configs through the CLI (in this process): whatever bytes, JSON or YAML
a user hands over, the command ends with status 0 or 2, at most two lines on stderr, no traceback, and no output
file when it fails. Hypothesis draws the inputs (seeded by its database and derandomised in CI); the example
counts keep the whole file to about 20-30 s on one core.

The command-line numbers (seeds, counts, durations, sigma) and the values inside frames files are fuzzed too: any
number a user types ends in 0 or 2 with one line, and frames the observer accepts give a posterior whose summary is
strict JSON with finite numbers (a puck at 1e30 once scored an accuracy of 1.0, sigma inf printed NaN)."""

import json
import math
from pathlib import Path

import numpy as np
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


#: Numbers as a user might type them: any integer or float (NaN, the infinities, 2**70 included) or other text.
#: The edges first: values that once passed a check and failed later (a seed of -1 or 2**70, sigma inf or 1e308).
typed_numbers = st.one_of(
    st.sampled_from(
        ["-1", "0", "inf", "-inf", "nan", "1e308", "1e-300", str(2**32), str(2**70), "1180591620717411303424"]
    ),
    st.integers(min_value=-(2**80), max_value=2**80).map(str),
    st.floats().map(repr),
    st.sampled_from(["-0", "0x10", "1_000", " 3", ""]),
    st.text(max_size=8),
)
NUMBER_OPTIONS = {
    "observe": ["--sigma", "--seed", "--segment-frames", "--trials"],
    "evaluate-catch": ["--episodes", "--seed", "--max-actions", "--epsilon", "--hidden"],
}


@FUZZ
@given(values=st.lists(st.tuples(st.integers(0, 4), typed_numbers), min_size=1, max_size=3))
def test_any_number_given_to_evaluate_catch_is_one_line(tmp_path, capsys, values):
    """The checkpoint does not exist, so numbers that all pass end in 2 on it, quickly."""
    options = NUMBER_OPTIONS["evaluate-catch"]
    words = [w for k, value in values for w in (options[k % len(options)], value)]
    assert _check(capsys, ["agent", "evaluate-catch", tmp_path / "none.pt", *words], tmp_path / "none.pt") == 2


def _strict_json(text: str):
    def refuse(name):
        raise AssertionError(f"{name} in the posterior: not JSON")

    return json.loads(text, parse_constant=refuse)


def _observe_checked(tmp_path, capsys, frames: np.ndarray, setups, *options: str) -> None:
    """``observe`` on ``frames`` with the truth: 0 or 2 in one line, and when 0 a strict-JSON posterior whose
    summary is finite and whose marginals are probabilities."""
    np.save(tmp_path / "frames.npy", frames)
    (tmp_path / "truth.json").write_text(json.dumps(setups))
    out = tmp_path / "post.json"
    out.unlink(missing_ok=True)
    argv = ["observe", tmp_path / "frames.npy", "--truth", tmp_path / "truth.json", "--out", out, *options]
    if _check(capsys, argv, out) == 0:
        document = _strict_json(out.read_text())
        assert all(math.isfinite(v) for v in document["summary"].values())
        assert 0.0 <= document["summary"]["mean_p_true"] <= 1.0
        for trial in document["trials"]:
            marginals = np.array(trial["force_marginals"] + [trial["heavy_marginal"]], dtype=object)
            for row in marginals:
                assert all(0.0 <= p <= 1.0 + 1e-9 for p in row) and abs(sum(row) - 1.0) < 1e-6


@settings(FUZZ, max_examples=15)
@given(values=st.lists(st.tuples(st.integers(0, 3), typed_numbers), min_size=1, max_size=3))
def test_any_number_given_to_observe_refuses_or_gives_finite_json(tmp_path, capsys, real_trial, values):
    options = NUMBER_OPTIONS["observe"]
    words = [w for k, value in values for w in (options[k % len(options)], value)]
    base, setups = real_trial
    _observe_checked(tmp_path, capsys, base, setups, *words)


@pytest.fixture(scope="module")
def real_trial(tmp_path_factory):
    """One generated trial of 10 frames (the shortest a set holds): frames a world makes, to break."""
    from physlearn.data.generate import DataConfig, generate
    from physlearn.data.shards import load_trials

    out = tmp_path_factory.mktemp("trial") / "set"
    manifest = generate(DataConfig(trials=1, frames_per_trial=10, trials_per_shard=1, workers=0), out, progress=False)
    return load_trials(out).frames[0].astype(np.float64), manifest["setups"]


@st.composite
def broken_frames(draw, base):
    """``base`` (T, 22) with a few values replaced (any float, a held flag of 7, an out-of-arena place) or one
    puck moved onto another."""
    frames = base.copy()
    for _ in range(draw(st.integers(1, 3))):
        t = draw(st.integers(0, len(frames) - 1))
        if draw(st.integers(0, 4)) == 0:
            i, j = draw(st.sampled_from([(0, 1), (1, 2), (2, 3), (0, 3)]))
            frames[t, 6 + 4 * j : 8 + 4 * j] = frames[t, 6 + 4 * i : 8 + 4 * i]
        else:
            value = draw(st.floats() | st.sampled_from([0.0, 1.0, 7.0, -0.5, 100.0, 1e30, 5.9, 0.21]))
            frames[t, draw(st.integers(0, 21))] = value
    return frames


@settings(FUZZ, max_examples=15)
@given(data=st.data())
def test_observe_on_any_frames_values_refuses_or_gives_finite_json(tmp_path, capsys, real_trial, data):
    base, setups = real_trial
    _observe_checked(tmp_path, capsys, data.draw(broken_frames(base)), setups)


if __name__ == "__main__":
    pytest.main([__file__, "-q"])
