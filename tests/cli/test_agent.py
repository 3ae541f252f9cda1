"""Smoke tests of `physlearn agent` with tiny budgets, and its one-line exit-2 errors."""

import json
import subprocess
import sys

import pytest

TINY = [
    "--set",
    "total_actions=1500",
    "--set",
    "learn_start=200",
    "--set",
    "agent.batch_size=32",
    "--set",
    "agent.hidden=6",
    "--set",
    "rollout.worlds_per_worker=8",
    "--set",
    "rollout.chunk_actions=20",
    "--set",
    "rollout.max_episode_actions=30",
    "--set",
    "max_minutes=0",
    "--set",
    "log_every_s=0",
]


def physlearn(*args, timeout=120):
    return subprocess.run([sys.executable, "-m", "physlearn", *args], capture_output=True, text=True, timeout=timeout)


def _one_line_exit_2(proc, *words):
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    for w in words:
        assert w in lines[0]


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    run_dir = tmp_path_factory.mktemp("catch")
    proc = physlearn(
        "agent", "pretrain-catch", "--config", "configs/catch.yaml", "--serial", *TINY, "--set", f"run_dir={run_dir}"
    )
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    assert result["actions"] >= 1500
    return run_dir


def test_pretrain_writes_config_metrics_checkpoint(trained):
    assert (trained / "config.yaml").exists()
    assert (trained / "metrics.jsonl").read_text().strip()
    assert (trained / "checkpoints" / "latest.pt").exists()


def _resume(run_dir, override: str):
    """``agent pretrain-catch --resume`` of ``run_dir`` at the tiny settings with one ``key=value`` on top."""
    return physlearn(
        "agent", "pretrain-catch", "--serial", "--resume", *TINY, "--set", override, "--set", f"run_dir={run_dir}"
    )


def test_resume_continues(trained):
    proc = _resume(trained, "total_actions=3000")
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    assert result["actions"] >= 3000 and result["reason"] == "budget"
    meta = json.loads((trained / "checkpoints" / "latest.json").read_text())
    assert meta["counters"]["actions"] >= 3000


def test_evaluate_prints_table_and_json(trained):
    proc = physlearn(
        "agent", "evaluate-catch", str(trained / "checkpoints" / "latest.pt"), "--episodes", "8", "--max-actions", "40"
    )
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert any("Random agent" in line for line in lines) and any("Pre-trained agent" in line for line in lines)
    last = json.loads(lines[-1])
    assert set(last) == {"success_rate", "mean_actions", "random_success_rate", "random_mean_actions"}


def test_bad_config_key_is_one_line():
    _one_line_exit_2(physlearn("agent", "pretrain-catch", "--set", "agent.nope=3"), "agent.nope", "unknown key")


def test_wrong_type_and_out_of_range_are_one_line():
    _one_line_exit_2(physlearn("agent", "pretrain-catch", "--set", "agent.batch_size=big"), "agent.batch_size")
    _one_line_exit_2(physlearn("agent", "pretrain-catch", "--set", "agent.gamma=1.5"), "agent.gamma", "maximum")


def test_resume_with_other_hidden_size_is_one_line(trained):
    _one_line_exit_2(_resume(trained, "agent.hidden=9"), "hidden size 6")


def test_evaluate_checkpoint_mismatch_and_missing(trained, tmp_path):
    _one_line_exit_2(physlearn("agent", "evaluate-catch", str(tmp_path / "none.pt")), "no such checkpoint")
    _one_line_exit_2(
        physlearn("agent", "evaluate-catch", str(trained / "checkpoints" / "latest.pt"), "--hidden", "22"),
        "hidden size 6",
    )
    junk = tmp_path / "junk.pt"
    junk.write_bytes(b"not a checkpoint")
    (tmp_path / "junk.json").write_text("{}")
    _one_line_exit_2(physlearn("agent", "evaluate-catch", str(junk)), "junk.pt")
