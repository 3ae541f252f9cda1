"""Every class of bad input ends in one line naming the problem and exit status 2, and leaves no output behind.

One parametrised test per class, several inputs each; the CLI runs in this process (``main(argv)``).
"""

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest
import torch
from one_line import one_line_exit_2

from physlearn.cli.main import main
from physlearn.config import config_to_dict
from physlearn.config_files import CONFIG_DIR
from physlearn.data.shards import shard_bytes
from physlearn.models.factory import CHECKPOINT_FORMAT, ModelConfig, checkpoint_tensors
from physlearn.models.lstm import WorldPredictor
from physlearn.runs import save_checkpoint
from physlearn.world.constants import FRAMES_PER_ACTION, OPENING_FRAMES
from physlearn.world.layout import FRAME_SIZE
from physlearn.world.trials import MAX_REPLAY_VALUES

SPEC = {
    "setup": [3, 0, -3, 0, 0, 3, "A"],
    "start": {"pos": [[1, 1], [2, 2], [3, 3], [4, 1]], "vel": [[0, 0], [1, 0], [0, 1], [2, 2]]},
    "actions": [1, 1, 5, 0],
}
TINY = [
    "--set",
    "trials=4",
    "--set",
    "frames_per_trial=70",
    "--set",
    "trials_per_shard=2",
    "--set",
    "workers=0",
    "--no-progress",
]
TEST_CONFIG = str(CONFIG_DIR / "data" / "test.yaml")


def _generate(out, *extra) -> list:
    """``physlearn data generate`` of the tiny test set into ``out``, with ``extra`` arguments."""
    return ["data", "generate", "--config", TEST_CONFIG, *TINY, "--out", out, *extra]


@pytest.fixture(scope="module")
def files(tmp_path_factory, generate_set):
    """Good inputs to break: a spec, a data set, a short data set, a predictor checkpoint; and a plain file."""
    root = tmp_path_factory.mktemp("bad_input")
    (root / "spec.json").write_text(json.dumps(SPEC))
    (root / "afile").write_text("x")
    (root / "adir.npy").mkdir()
    (root / "adir.gif").mkdir()
    generate_set(TEST_CONFIG, root / "set", *TINY)
    generate_set(TEST_CONFIG, root / "short", *TINY, "--set", "frames_per_trial=30")
    torch.manual_seed(0)
    config = ModelConfig(hidden=8)
    meta = {"format": CHECKPOINT_FORMAT, "model": config_to_dict(config), "step": 0, "epoch": 1, "lr": 1e-4}
    model = WorldPredictor(config)
    save_checkpoint(root / "good", checkpoint_tensors(model, torch.full((4,), 0.25)), meta)
    with torch.no_grad():
        next(model.parameters()).fill_(float("nan"))
    save_checkpoint(root / "nan", checkpoint_tensors(model, torch.full((4,), 0.25)), meta)
    return root


def _copy_set(files, tmp_path, edit=None, frames=None) -> Path:
    import shutil

    out = tmp_path / "edited"
    shutil.copytree(files / "set", out)
    manifest = json.loads((out / "manifest.json").read_text())
    if frames is not None:
        with np.load(out / "shard_00000.npz") as npz:
            arrays = {key: npz[key] for key in npz.files}
        arrays["frames"] = frames(arrays["frames"])
        data = shard_bytes(arrays)
        (out / "shard_00000.npz").write_bytes(data)
        manifest["shards"][0]["sha256"] = hashlib.sha256(data).hexdigest()
    if edit is not None:
        edit(manifest)
    (out / "manifest.json").write_text(json.dumps(manifest))
    return out


def _pretrain(files, run, *extra):
    return [
        "predictor",
        "pretrain",
        "--set",
        f"train_data={files / 'set'}",
        "--set",
        f"test_data={files / 'set'}",
        "--set",
        f"run_dir={run}",
        "--set",
        "epochs=1",
        "--set",
        "epoch_samples=40",
        "--no-progress",
        *extra,
    ]


NON_UTF8 = b'{"setup": "\xff\xfe"}'


@pytest.mark.parametrize(
    "target", ["spec", "data config", "pretrain config", "fidelity reference", "manifest", "checkpoint metadata"]
)
def test_bytes_that_are_not_utf8(files, tmp_path, capsys, target):
    bad = tmp_path / "bad.json"
    bad.write_bytes(NON_UTF8)
    if target == "spec":
        argv = ["simulate", bad]
    elif target == "data config":
        argv = ["data", "generate", "--config", bad, "--out", tmp_path / "out"]
    elif target == "pretrain config":
        argv = ["predictor", "pretrain", "--config", bad]
    elif target == "fidelity reference":
        argv = ["fidelity", "--reference", bad]
    elif target == "manifest":
        data = _copy_set(files, tmp_path)
        (data / "manifest.json").write_bytes(NON_UTF8)
        argv, bad = ["data", "inspect", data], data / "manifest.json"
    else:
        save_checkpoint(tmp_path / "ck", {"model": {}}, {})
        (tmp_path / "ck.json").write_bytes(NON_UTF8)
        argv, bad = ["predictor", "evaluate", tmp_path / "ck.pt", "--data", files / "set"], tmp_path / "ck.json"
    one_line_exit_2(argv, capsys, str(bad), "not UTF-8")
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("depth", [1000, 100_000])
@pytest.mark.parametrize("target", ["spec", "manifest", "checkpoint metadata"])
def test_deeply_nested_json(files, tmp_path, capsys, target, depth):
    deep = "[" * depth + "]" * depth
    if target == "spec":
        (tmp_path / "deep.json").write_text(deep)
        argv = ["simulate", tmp_path / "deep.json"]
    elif target == "manifest":
        data = _copy_set(files, tmp_path)
        (data / "manifest.json").write_text(deep)
        argv = ["data", "inspect", data]
    else:
        save_checkpoint(tmp_path / "ck", {"model": {}}, {})
        (tmp_path / "ck.json").write_text(deep)
        argv = ["predictor", "evaluate", tmp_path / "ck.pt", "--data", files / "set"]
    one_line_exit_2(argv, capsys, "nested too deeply" if depth > 10_000 else "")


@pytest.mark.parametrize(
    "make_argv, expected",
    [
        (lambda f: ["simulate", f / "spec.json", "--out", f / "afile" / "x.npy"], "which is a file"),
        (lambda f: ["simulate", f / "spec.json", "--out", f / "adir.npy"], "is a folder"),
        (lambda f: ["simulate", f / "spec.json", "--out", "/proc/physlearn_probe.npy"], "/proc"),
        (lambda f: ["render", f / "spec.json", "--out", f / "afile" / "x.gif"], "which is a file"),
        (lambda f: ["render", f / "spec.json", "--out", f / "adir.gif"], "is a folder"),
        (lambda f: _generate(f / "afile" / "set"), "is a file"),
        (lambda f: _generate(f / "afile"), "not a directory"),
        (lambda f: _generate("/proc/physlearn_probe"), "/proc"),
        (lambda f: _pretrain(f, f / "afile" / "run"), "is a file"),
        (lambda f: _pretrain(f, f / "afile"), "not a directory"),
        (
            lambda f: ["predictor", "evaluate", f / "good.pt", "--data", f / "set", "--json", f / "afile" / "e.json"],
            "which is a file",
        ),
        (
            lambda f: ["predictor", "evaluate", f / "good.pt", "--data", f / "set", "--json", f / "adir.npy"],
            "is a folder",
        ),
    ],
)
def test_output_paths_that_cannot_be_written(files, capsys, make_argv, expected):
    captured = one_line_exit_2(make_argv(files), capsys, expected)
    assert captured.out == ""  # refused before any work (evaluate prints its tables only after the check)


@pytest.mark.parametrize(
    "make_argv, expected",
    [
        (
            lambda f, t: _generate(t / "o", "--set", "seed=-1"),
            "seed: -1 is below the minimum 0",
        ),
        (lambda f, t: _pretrain(f, t / "r", "--set", "seed=-5"), "seed: -5 is below the minimum 0"),
        (lambda f, t: ["predictor", "evaluate", f / "good.pt", "--data", f / "set", "--seed", "-1"], "--seed"),
        (lambda f, t: ["bench", "sim", "--seed", "-1"], "--seed"),
        (
            lambda f, t: ["agent", "pretrain-catch", "--set", f"run_dir={t / 'c'}", "--set", "seed=-3", "--serial"],
            "seed: -3 is below the minimum 0",
        ),
    ],
)
def test_negative_seeds(files, tmp_path, capsys, make_argv, expected):
    one_line_exit_2(make_argv(files, tmp_path), capsys, expected)
    assert not (tmp_path / "o").exists() and not (tmp_path / "r").exists() and not (tmp_path / "c").exists()


@pytest.mark.parametrize(
    "make_argv, expected",
    [
        (
            lambda f, t: _generate(t / "o", "--set", f"seed={2**70}"),
            "too large",
        ),
        (
            lambda f, t: _generate(t / "o", "--set", "trials=1000000000000"),
            "trials",
        ),
        (
            lambda f, t: _generate(t / "o", "--set", "trials=20000", "--set", "trials_per_shard=20000"),
            "trials_per_shard",
        ),
        (
            lambda f, t: _generate(t / "o", "--set", "trials=200000", "--set", "frames_per_trial=100005"),
            "GB in memory",
        ),
        (
            lambda f, t: _generate(t / "o", "--set", "workers=100000"),
            "workers",
        ),
        (lambda f, t: _pretrain(f, t / "r", "--set", "threads=100000"), "threads"),
        (
            lambda f, t: ["predictor", "evaluate", f / "good.pt", "--data", f / "set", "--threads", "100000"],
            "--threads",
        ),
    ],
)
def test_numbers_too_large_for_their_use(files, tmp_path, capsys, make_argv, expected):
    one_line_exit_2(make_argv(files, tmp_path), capsys, expected)
    assert not (tmp_path / "o").exists() and not (tmp_path / "r").exists()


@pytest.mark.parametrize(
    "edit, expected",
    [
        (lambda m: m.__setitem__("trials", str(m["trials"])), "'trials' must be a non-negative integer, got '4'"),
        (lambda m: m.__setitem__("frames_per_trial", 70.5), "'frames_per_trial' must be a non-negative integer"),
        (lambda m: m.__setitem__("shards", {"a": 1}), "'shards' must be a list"),
        (lambda m: m["shards"][0].__setitem__("trials", "2"), "shards[0].trials must be a non-negative integer"),
        (lambda m: m["shards"][1].__setitem__("sha256", 5), "shards[1].sha256 must be a string"),
        (lambda m: m["shards"].__setitem__(0, "shard_00000.npz"), "shards[0] must be an object"),
    ],
)
def test_manifest_fields_of_the_wrong_type(files, tmp_path, capsys, edit, expected):
    one_line_exit_2(["data", "inspect", _copy_set(files, tmp_path, edit)], capsys, expected)


@pytest.mark.parametrize("name", ["../set/shard_00000.npz", "/etc/hostname", "sub/shard_00000.npz", "..", ""])
def test_shard_entries_must_stay_inside_the_set(files, tmp_path, capsys, name):
    data = _copy_set(files, tmp_path, lambda m: m["shards"][0].__setitem__("file", name))
    one_line_exit_2(["data", "inspect", data], capsys, "shards[0].file must name a file inside the set")


@pytest.mark.parametrize("bench", ["sim", "predictor"])
@pytest.mark.parametrize("seconds", ["0", "-1", "nan", "inf", "1e9", "abc"])
def test_bench_seconds_must_be_a_positive_time(capsys, bench, seconds):
    one_line_exit_2(["bench", bench, "--seconds", seconds], capsys, "--seconds")


@pytest.mark.parametrize("fps", ["0.001", "0.5", "0", "-3", "61", "nan"])
@pytest.mark.parametrize("suffix", [".gif", ".mp4"])
def test_render_fps_outside_1_to_60(files, tmp_path, capsys, fps, suffix):
    out = tmp_path / f"video{suffix}"
    one_line_exit_2(["render", files / "spec.json", "--out", out, "--fps", fps], capsys, "--fps")
    assert not out.exists()


@pytest.mark.parametrize("frames", [30, 10, 6])
def test_evaluation_data_too_short_for_a_window(files, tmp_path, capsys, frames):
    data = _copy_set(files, tmp_path, frames=lambda f: f[:, :frames])
    data_manifest = json.loads((data / "manifest.json").read_text())
    if frames != 70:  # both shards must agree with the manifest: cut the second one too
        with np.load(data / "shard_00001.npz") as npz:
            arrays = {key: npz[key] for key in npz.files}
        arrays["frames"] = arrays["frames"][:, :frames]
        payload = shard_bytes(arrays)
        (data / "shard_00001.npz").write_bytes(payload)
        data_manifest["shards"][1]["sha256"] = hashlib.sha256(payload).hexdigest()
        data_manifest["frames_per_trial"] = frames
        (data / "manifest.json").write_text(json.dumps(data_manifest))
    captured = one_line_exit_2(
        ["predictor", "evaluate", files / "good.pt", "--data", data, "--json", tmp_path / "e.json"], capsys, "too short"
    )
    assert captured.out == "" and not (tmp_path / "e.json").exists()


@pytest.mark.parametrize("rollouts", ["1000000000", "65537", "0", "-4"])
def test_rollout_counts_that_cannot_fit(files, capsys, rollouts):
    captured = one_line_exit_2(
        ["predictor", "evaluate", files / "good.pt", "--data", files / "set", "--rollouts", rollouts],
        capsys,
        "rollouts",
    )
    assert captured.out == ""


@pytest.mark.parametrize("key", [".trials", "trials.", "model..hidden", " .x"])
def test_set_keys_with_an_empty_part_are_named(files, tmp_path, capsys, key):
    one_line_exit_2(_pretrain(files, tmp_path / "r", "--set", f"{key}=5"), capsys, repr(key), "empty part")
    assert not (tmp_path / "r").exists()


@pytest.mark.parametrize(
    "text", ["trials: 4\ntrials: 8\n", "name: a\nseed: 1\nname: b\n", "model:\n  hidden: 4\n  hidden: 5\n"]
)
def test_duplicate_yaml_keys_are_refused(tmp_path, capsys, text):
    config = tmp_path / "dup.yaml"
    config.write_text(text)
    command = ["predictor", "pretrain"] if "model" in text else ["data", "generate", "--out", tmp_path / "o"]
    one_line_exit_2([*command, "--config", config], capsys, str(config), "duplicate key")


@pytest.mark.parametrize(
    "command, key",
    [(["predictor", "pretrain"], "checkpoint_steps = 5000 (int"), (["data", "generate"], "exclude_setups = [] (list")],
)
def test_print_config_lists_every_key(capsys, command, key):
    assert main([*command, "--print-config"]) == 0
    assert key in capsys.readouterr().out


@pytest.mark.parametrize("value", [np.nan, np.inf])
@pytest.mark.parametrize("where", ["data inspect", "pretrain", "evaluate data"])
def test_nan_in_data_is_refused_where_it_enters(files, tmp_path, capsys, value, where):
    def poison(frames):
        frames = frames.copy()
        frames[1, 7, 9] = value
        return frames

    data = _copy_set(files, tmp_path, frames=poison)
    argv = {
        "data inspect": ["data", "inspect", data],
        "pretrain": [
            "predictor",
            "pretrain",
            "--set",
            f"train_data={data}",
            "--set",
            f"test_data={files / 'set'}",
            "--set",
            f"run_dir={tmp_path / 'r'}",
            "--no-progress",
        ],
        "evaluate data": ["predictor", "evaluate", files / "good.pt", "--data", data],
    }[where]
    one_line_exit_2(argv, capsys, "shard_00000.npz", "NaN or infinite", "trial 1, frame 7, column 9")
    assert not (tmp_path / "r").exists()


@pytest.mark.parametrize("command", ["evaluate", "active"])
def test_nan_weights_are_refused_where_they_enter(files, tmp_path, capsys, command):
    if command == "evaluate":
        argv = ["predictor", "evaluate", files / "good.pt", files / "nan.pt", "--data", files / "set"]
    else:
        argv = [
            "train",
            "random",
            "--serial",
            "--set",
            f"run_dir={tmp_path / 't'}",
            "--set",
            f"predictor.checkpoint={files / 'nan.pt'}",
        ]
    captured = one_line_exit_2(argv, capsys, "nan.pt", "NaN or infinite")
    assert captured.out == ""


#: The fewest actions whose replay holds more than MAX_REPLAY_VALUES numbers (2.4 million: a 40-million-action file
#: took 37 s to write and read for the same one line).
JUST_TOO_MANY_ACTIONS = (MAX_REPLAY_VALUES // FRAME_SIZE - OPENING_FRAMES) // FRAMES_PER_ACTION + 1


def _spec_with_speed(speed):
    return {**SPEC, "start": {"pos": SPEC["start"]["pos"], "vel": [[0, 0], [speed, 0], [0, 0], [0, 0]]}}


@pytest.mark.parametrize(
    "content, expected",
    [
        (_spec_with_speed(1000.0), "start.vel[1]: speed 1000 m/s is above the maximum start speed 100 m/s"),
        (_spec_with_speed(1e6), "maximum start speed"),
        (_spec_with_speed(100.001), "maximum start speed"),
        ([SPEC] * 16385, "at most 16384"),
        ({**SPEC, "actions": [0] * JUST_TOO_MANY_ACTIONS}, "too long to replay"),
    ],
)
def test_physical_limits_of_specs(tmp_path, capsys, content, expected):
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps(content))
    one_line_exit_2(["simulate", spec, "--out", tmp_path / "f.npy"], capsys, expected)
    assert not (tmp_path / "f.npy").exists()


NO_FORCE_SETUPS = "[" + ",".join(f"[0,0,0,0,0,0,{h}]" for h in "ABCD") + ",[0,0,0,0,0,0,same]]"


@pytest.mark.parametrize(
    "overrides, expected",
    [
        (
            ["--set", "no_force_fraction=0.5", "--set", f"exclude_setups={NO_FORCE_SETUPS}"],
            "excludes all 5 setups without forces",
        ),
        (
            ["--set", "no_force_fraction=1.0", "--set", f"exclude_setups={NO_FORCE_SETUPS}"],
            "excludes all 5 setups without forces",
        ),
    ],
)
def test_a_data_config_whose_exclusions_leave_no_setup_errors(tmp_path, capsys, overrides, expected):
    one_line_exit_2(_generate(tmp_path / "o", *overrides), capsys, expected)
    assert not (tmp_path / "o").exists()


def test_start_speeds_up_to_the_maximum_simulate(tmp_path, capsys):
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps(_spec_with_speed(100.0)))
    assert main(["simulate", str(spec), "--out", str(tmp_path / "f.npy")]) == 0
    frames = np.load(tmp_path / "f.npy")
    assert np.isfinite(frames).all()


def _impossible(kind):
    """An edit of frames (N, T, 22) that no world makes: (edit, words the message must hold)."""

    def edit(frames):
        frames = frames.copy()
        if kind == "far":
            frames[1, 7, 6] = 1e30  # puck A's x
        elif kind == "beyond the wall":
            frames[1, 7, 6] = 100.0
        elif kind == "negative":
            frames[1, 7, 7] = -0.5  # puck A's y
        elif kind == "held 7":
            frames[1, 7, 3] = 7.0  # puck B's held flag
        elif kind == "coincident":
            frames[1, 7, 10:12] = frames[1, 7, 6:8]  # puck B on puck A
        return frames

    expected = {
        "far": "puck A at x = 1e+30 m is outside the arena",
        "beyond the wall": "puck A at x = 100 m is outside the arena",
        "negative": "puck A at y = -0.5 m is outside the arena",
        "held 7": "held flag of puck B is 7, not 0 or 1",
        "coincident": "pucks A and B overlap",
    }[kind]
    return edit, expected


@pytest.mark.parametrize("kind", ["far", "beyond the wall", "negative", "held 7", "coincident"])
@pytest.mark.parametrize("where", ["data inspect", "pretrain", "evaluate data", "observe set", "observe npy"])
def test_frames_no_world_makes_are_refused_where_they_enter(files, tmp_path, capsys, kind, where):
    edit, expected = _impossible(kind)
    if where == "observe npy":
        with np.load(files / "set" / "shard_00000.npz") as npz:
            np.save(tmp_path / "frames.npy", edit(npz["frames"]))
        argv = ["observe", tmp_path / "frames.npy", "--out", tmp_path / "post.json"]
        one_line_exit_2(argv, capsys, "frames.npy[1][7]", expected)
        assert not (tmp_path / "post.json").exists()
        return
    data = _copy_set(files, tmp_path, frames=edit)
    argv = {
        "data inspect": ["data", "inspect", data],
        "pretrain": [*_pretrain(files, tmp_path / "r"), "--set", f"train_data={data}"],
        "evaluate data": ["predictor", "evaluate", files / "good.pt", "--data", data],
        "observe set": ["observe", data, "--out", tmp_path / "post.json"],
    }[where]
    one_line_exit_2(argv, capsys, "shard_00000.npz: trial[1][7]", expected)
    assert not (tmp_path / "r").exists() and not (tmp_path / "post.json").exists()


@pytest.mark.parametrize(
    "array, expected",
    [
        (np.full((1, 70, 22), 1.0 + 1.0j), "must be real numbers, got dtype complex128"),
        (np.zeros((0, 70, 22)), "holds no trials"),
    ],
)
def test_frames_files_must_be_real_and_hold_a_trial(tmp_path, capsys, array, expected):
    np.save(tmp_path / "frames.npy", array)
    one_line_exit_2(["observe", tmp_path / "frames.npy"], capsys, "frames.npy", expected)


@pytest.mark.parametrize(
    "argv, expected",
    [
        (["agent", "evaluate-catch", "x.pt", "--seed", "-1"], "--seed: '-1' must be in [0, 2**32)"),
        (["agent", "evaluate-catch", "x.pt", "--seed", str(2**70)], "in [0, 2**32)"),
        (["agent", "evaluate-catch", "x.pt", "--episodes", "1180591620717411303424"], "in [1, 100000]"),
        (["agent", "evaluate-catch", "x.pt", "--epsilon", "nan"], "--epsilon"),
        (["observe", "x.npy", "--seed", "-1"], "in [0, 2**32)"),
        (["observe", "x.npy", "--seed", str(2**70)], "in [0, 2**32)"),
        (["observe", "x.npy", "--sigma", "inf"], "in [1e-06, 1000] metres"),
        (["observe", "x.npy", "--sigma", "1e308"], "in [1e-06, 1000] metres"),
        (["observe", "x.npy", "--sigma", "0"], "in [1e-06, 1000] metres"),
        (["observe", "x.npy", "--trials", "0"], "at least 1"),
        (["bench", "sim", "--seconds", "1e-300"], "in [0.1, 3600] seconds"),
        (["bench", "predictor", "--seconds", "1e-9"], "in [0.1, 3600] seconds"),
        (["bench", "rqn", "--seconds", "1e-9"], "in [0.1, 3600] seconds"),
        (["bench", "observer", "--seconds", "1e-9"], "in [0.1, 3600] seconds"),
        (["bench", "segments", "--seconds", "1e-9"], "in [0.1, 3600] seconds"),
    ],
)
def test_cli_numbers_outside_their_range(capsys, argv, expected):
    one_line_exit_2(argv, capsys, expected)


def test_an_empty_method_list_is_refused_before_anything_is_written(tmp_path, capsys):
    run_dir = tmp_path / "cmp"
    argv = ["experiment", "compare", "--no-progress", "--set", f"run_dir={run_dir}", "--set", "methods=[]"]
    one_line_exit_2(argv, capsys, "methods: is empty")
    assert not run_dir.exists()


def test_checkpoint_paths_are_named_as_given(files, tmp_path, capsys):
    (tmp_path / "loop.pt").symlink_to(tmp_path / "loop.pt")
    one_line_exit_2(["agent", "evaluate-catch", tmp_path / "loop.pt"], capsys, "loop.pt", "symbolic link")
    (tmp_path / "empty.json").write_text("{}")
    one_line_exit_2(["agent", "evaluate-catch", tmp_path / "empty.json"], capsys, "empty.json: is not a checkpoint")
    actor_weights = {"network": {"head.weight": torch.zeros(6, 8)}}
    save_checkpoint(tmp_path / "agent", actor_weights, {"hidden": 8, "step": 0})
    argv = ["predictor", "evaluate", tmp_path / "agent.pt", "--data", files / "set"]
    one_line_exit_2(argv, capsys, "agent.pt: is an RQN agent's checkpoint")


def test_a_full_disk_names_the_file_and_keeps_what_was_written(files, tmp_path, capsys, monkeypatch):
    """ENOSPC simulated on the second shard's write (a real full disk needs a mount, i.e. root)."""
    import errno
    import os

    write_bytes = Path.write_bytes

    def full_on_the_second_shard(self, data):
        if self.name.startswith(".shard_00001."):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return write_bytes(self, data)

    out = tmp_path / "set"
    monkeypatch.setattr(Path, "write_bytes", full_on_the_second_shard)
    one_line_exit_2(_generate(out), capsys, f"{out / 'shard_00001.npz'}: No space left on device", "are kept")
    assert json.loads((out / "partial.json").read_text())["shards"].keys() == {"0"}
    monkeypatch.undo()
    assert main([str(a) for a in _generate(out)]) == 0  # the same command finishes the set, to the same bytes
    assert {p.name: p.read_bytes() for p in out.iterdir()} == {
        p.name: p.read_bytes() for p in (files / "set").iterdir()
    }


def test_an_os_error_naming_no_file_is_an_internal_error_with_its_traceback(tmp_path, capsys, monkeypatch):
    """Not "output: No such file or directory": the user gave no such path (a vanished working directory did it)."""
    import errno

    import physlearn.data.generate as generate_module

    def vanished_cwd(config):
        raise FileNotFoundError(errno.ENOENT, "No such file or directory")

    monkeypatch.setattr(generate_module, "plan_shards", vanished_cwd)
    with pytest.raises(FileNotFoundError):
        main([str(a) for a in _generate(tmp_path / "set")])
    assert "output" not in capsys.readouterr().err


@pytest.mark.parametrize(
    "argv, key",
    [
        (["agent", "pretrain-catch", "--set", "replay_capacity=100000000000"], "replay_capacity"),
        (["train", "random", "--set", "rqn.replay_capacity=100000000000"], "rqn.replay_capacity"),
        (["experiment", "compare", "--set", "active.replay_capacity=20000000"], "active.rqn.replay_capacity"),
        (["experiment", "compare", "--set", "pretrain.train_trials=10000000"], "pretrain.train_trials"),
        (["predictor", "pretrain", "--set", "model.hidden=100000"], "model.hidden"),
        (["predictor", "pretrain", "--set", "batch_size=10000000"], "batch_size"),
        (["experiment", "compare", "--set", "active.knowledge.hypotheses=5000"], "active.knowledge.hypotheses"),
        # budgets, whose time grows with them
        (["experiment", "compare", "--set", "active.frames=1000000000000"], "active.frames"),
        (["experiment", "compare", "--set", "pretrain.catch_actions=1000000000000"], "pretrain.catch_actions"),
        (["experiment", "compare", "--set", "pretrain.epochs=1000000"], "pretrain.epochs"),
        (["agent", "pretrain-catch", "--set", "total_actions=1000000000000"], "total_actions"),
        (["predictor", "pretrain", "--set", "epochs=1000000"], "epochs"),
        (["predictor", "pretrain", "--set", "epoch_samples=10000000000"], "epoch_samples"),
        (["experiment", "figure-6-3", "--set", "loops=100000"], "loops"),
    ],
)
def test_keys_whose_memory_or_time_grows_are_bounded(tmp_path, capsys, argv, key):
    run_dir = tmp_path / "run"
    one_line_exit_2([*argv, "--set", f"run_dir={run_dir}"], capsys, f"{key}: ", "is above the maximum")
    assert not run_dir.exists()
