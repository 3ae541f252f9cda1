"""Smoke tests of `physlearn agent` with tiny budgets, and its one-line exit-2 errors.

The commands run in this process (``main(argv)``); one bad-input case runs as a real process, whose whole stderr
must be the one line.
"""

import json
import subprocess
import sys

import pytest
from one_line import one_line_exit_2

from physlearn.cli.main import main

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


def _last_json(capsys) -> dict:
    """The JSON result line a command printed last (its stdout, captured in this process)."""
    return json.loads(capsys.readouterr().out.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """A tiny serial catch pre-training run, in this process (a subprocess added its imports' seconds to the run)."""
    run_dir = tmp_path_factory.mktemp("catch")
    argv = ["agent", "pretrain-catch", "--config", "configs/catch.yaml", "--serial", *TINY]
    assert main([*argv, "--set", f"run_dir={run_dir}"]) == 0
    meta = json.loads((run_dir / "checkpoints" / "latest.json").read_text())
    assert meta["counters"]["actions"] >= 1500
    return run_dir


def test_pretrain_writes_config_metrics_checkpoint(trained):
    assert (trained / "config.yaml").exists()
    assert (trained / "metrics.jsonl").read_text().strip()
    assert (trained / "checkpoints" / "latest.pt").exists()


def _resume(run_dir, override: str) -> list[str]:
    """``agent pretrain-catch --resume`` of ``run_dir`` at the tiny settings with one ``key=value`` on top."""
    return ["agent", "pretrain-catch", "--serial", "--resume", *TINY, "--set", override, "--set", f"run_dir={run_dir}"]


def test_resume_continues(trained, capsys):
    capsys.readouterr()
    assert main(_resume(trained, "total_actions=2000")) == 0
    result = _last_json(capsys)
    assert result["actions"] >= 2000 and result["reason"] == "budget"
    meta = json.loads((trained / "checkpoints" / "latest.json").read_text())
    assert meta["counters"]["actions"] >= 2000


def test_evaluate_prints_table_and_json(trained, capsys):
    capsys.readouterr()
    argv = ["agent", "evaluate-catch", str(trained / "checkpoints" / "latest.pt"), "--episodes", "8"]
    assert main([*argv, "--max-actions", "40"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert any("Random agent" in line for line in lines) and any("Pre-trained agent" in line for line in lines)
    last = json.loads(lines[-1])
    assert set(last) == {"success_rate", "mean_actions", "random_success_rate", "random_mean_actions"}


def test_bad_config_key_is_one_line_of_the_whole_process():
    """A real process: nothing else (an import's warning, a Ray banner) reaches its stderr either."""
    proc = physlearn("agent", "pretrain-catch", "--set", "agent.nope=3")
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    (line,) = proc.stderr.strip().splitlines()
    assert "agent.nope" in line and "unknown key" in line


def test_wrong_type_and_out_of_range_are_one_line(capsys):
    one_line_exit_2(["agent", "pretrain-catch", "--set", "agent.batch_size=big"], capsys, "agent.batch_size")
    one_line_exit_2(["agent", "pretrain-catch", "--set", "agent.gamma=1.5"], capsys, "agent.gamma", "maximum")


def test_resume_with_other_hidden_size_is_one_line(trained, capsys):
    one_line_exit_2(_resume(trained, "agent.hidden=9"), capsys, "hidden size 6")


def test_evaluate_checkpoint_mismatch_and_missing(trained, tmp_path, capsys):
    one_line_exit_2(["agent", "evaluate-catch", tmp_path / "none.pt"], capsys, "no such checkpoint")
    one_line_exit_2(
        ["agent", "evaluate-catch", trained / "checkpoints" / "latest.pt", "--hidden", "22"], capsys, "hidden size 6"
    )
    junk = tmp_path / "junk.pt"
    junk.write_bytes(b"not a checkpoint")
    (tmp_path / "junk.json").write_text("{}")
    one_line_exit_2(["agent", "evaluate-catch", junk], capsys, "junk.pt")
