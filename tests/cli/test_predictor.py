"""``physlearn predictor pretrain/evaluate`` and ``bench predictor`` end to end; bad checkpoints exit 2."""

import json

import pytest

from physlearn.cli.main import main

TINY = [
    "--set",
    "trials=4",
    "--set",
    "frames_per_trial=90",
    "--set",
    "trials_per_shard=2",
    "--set",
    "workers=0",
    "--no-progress",
]


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    root = tmp_path_factory.mktemp("pred")
    for name in ("train", "test"):
        assert (
            main(["data", "generate", "--config", f"configs/data/{name}.yaml", "--out", str(root / name), *TINY]) == 0
        )
    common = [
        "--set",
        f"train_data={root / 'train'}",
        "--set",
        f"test_data={root / 'test'}",
        "--set",
        "epochs=2",
        "--set",
        "checkpoint_every=1",
        "--set",
        "epoch_samples=60",
        "--set",
        "batch_size=30",
        "--no-progress",
    ]
    assert main(["predictor", "pretrain", "--set", f"run_dir={root / 'add'}", *common]) == 0
    assert (
        main(
            [
                "predictor",
                "pretrain",
                "--set",
                f"run_dir={root / 'dir'}",
                "--set",
                "model.kind=direct",
                "--set",
                "lr=1.0e-5",
                *common,
            ]
        )
        == 0
    )
    return root


def test_evaluate_prints_table_and_rollouts(trained, capsys, tmp_path):
    capsys.readouterr()
    ckpts = [str(trained / run / "checkpoints" / f"epoch_000{e}.pt") for run in ("add", "dir") for e in (1, 2)]
    assert (
        main(
            [
                "predictor",
                "evaluate",
                *ckpts,
                "--data",
                str(trained / "test"),
                "--rollouts",
                "8",
                "--json",
                str(tmp_path / "e.json"),
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    assert "| Model & baseline | Learning rate | 1 epochs | 2 epochs |" in out
    assert "| Additive model | 0.0001 |" in out and "| Direct model | 1e-05 |" in out
    assert "Infinite inertia baseline" in out and "60 frames" in out
    figures = json.loads((tmp_path / "e.json").read_text())
    assert set(figures["rollout_error_m"]["infinite_inertia"]) == {"1", "5", "30", "60"}
    # each model's paired difference from constant velocity, printed and saved with its interval over trials
    assert "Rollout error minus constant velocity's from the same starts (mm)" in out
    difference = figures["rollout_minus_constant_velocity_m"][ckpts[0]]["60"]
    errors = figures["rollout_error_m"]
    assert difference["mean"] == pytest.approx(errors[ckpts[0]]["60"] - errors["constant_velocity"]["60"], abs=1e-6)
    assert difference["ci"][0] <= difference["ci"][1]


def test_bad_checkpoints_exit_2_with_one_line(trained, capsys, tmp_path):
    data = ["--data", str(trained / "test")]
    junk = tmp_path / "junk.pt"
    junk.write_text("not a checkpoint")
    (tmp_path / "junk.json").write_text("{}")
    cases = [(junk, "not a physlearn checkpoint")]
    ckpt = trained / "add" / "checkpoints" / "epoch_0001"
    other = tmp_path / "other.pt"
    other.write_bytes(ckpt.with_suffix(".pt").read_bytes())
    meta = json.loads(ckpt.with_suffix(".json").read_text())
    meta["model"]["hidden"] = 10
    (tmp_path / "other.json").write_text(json.dumps(meta))
    cases.append((other, "do not fit"))
    rqn = tmp_path / "rqn.pt"
    rqn.write_bytes(ckpt.with_suffix(".pt").read_bytes())
    (tmp_path / "rqn.json").write_text(json.dumps({**meta, "format": "physlearn.rqn"}))
    cases.append((rqn, "not a world predictor"))
    cases.append((tmp_path / "absent.pt", "no such checkpoint"))
    capsys.readouterr()
    for path, problem in cases:
        assert main(["predictor", "evaluate", str(path), *data]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and str(path) in err[0] and problem in err[0], err


def test_pretrain_bad_config_key_exits_2(capsys):
    assert main(["predictor", "pretrain", "--set", "model.size=3"]) == 2
    assert "model.size" in capsys.readouterr().err


def test_bench_predictor_last_line(capsys):
    assert main(["bench", "predictor", "--seconds", "0.2"]) == 0
    last = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert last["bench"] == "predictor" and set(last) >= {"batch1_sps", "batched_sps", "ratio"}
    assert last["ratio"] > 1
