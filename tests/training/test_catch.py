import json

import pytest
import torch

from physlearn.config_files import resolve_config_path
from physlearn.errors import InputError
from physlearn.runs import Run, load_checkpoint
from physlearn.training.catch import CatchTrainer, load_catch_config

TINY = [
    "serial=true",
    "total_actions=3000",
    "learn_start=300",
    "replay_ratio=1.0",
    "agent.batch_size=32",
    "agent.hidden=6",
    "rollout.worlds_per_worker=8",
    "rollout.chunk_actions=20",
    "rollout.max_episode_actions=30",
    "log_every_s=0",
    "max_minutes=0",
]


def test_serial_training_logs_and_resumes(tmp_path):
    cfg = load_catch_config(None, TINY + [f"run_dir={tmp_path}"])
    run = Run(tmp_path, tensorboard=False)
    first = CatchTrainer(cfg, run).train()
    assert first["actions"] >= 3000 and first["updates"] > 0 and first["episodes"] > 0
    lines = run.read_metrics()
    tags = set().union(*lines)
    for tag in (
        "agent/success_rate",
        "agent/actions_to_catch",
        "agent/epsilon",
        "agent/td_loss",
        "perf/env_frames_per_s",
        "rollout/policy_lag",
        "rollout/chunk_actions",
    ):
        assert tag in tags, tag
    ckpt = run.latest_checkpoint()
    meta = json.loads(ckpt.with_suffix(".json").read_text())
    assert meta["counters"]["actions"] == first["actions"]
    # resume continues the counters up to a larger budget
    cfg2 = load_catch_config(None, TINY + [f"run_dir={tmp_path}", "total_actions=6000"])
    second = CatchTrainer(cfg2, run, resume_from=ckpt)
    assert second.counters["updates"] == first["updates"] and second.learner.updates == first["updates"]
    result = second.train()
    assert result["actions"] >= 6000 - first["actions"] and second.counters["actions"] >= 6000
    assert second.counters["episodes"] > first["episodes"]


def test_resume_with_another_hidden_size_is_bad_input(tmp_path):
    cfg = load_catch_config(None, TINY + [f"run_dir={tmp_path}", "total_actions=400"])
    run = Run(tmp_path, tensorboard=False)
    CatchTrainer(cfg, run).train()
    other = load_catch_config(None, TINY + [f"run_dir={tmp_path}", "agent.hidden=9"])
    with pytest.raises(InputError, match="hidden size 6"):
        CatchTrainer(other, run, resume_from=run.latest_checkpoint())


def test_config_errors_name_the_key():
    with pytest.raises(InputError, match="agent.nope"):
        load_catch_config(None, ["agent.nope=1"])
    with pytest.raises(InputError, match="rollout.workers"):
        load_catch_config(None, ["rollout.workers=0"])
    with pytest.raises(InputError, match="agent.gamma"):
        load_catch_config(None, ["agent.gamma=abc"])
    assert load_catch_config(resolve_config_path("catch"), []).agent.hidden == 22


def test_two_serial_runs_with_one_seed_give_the_same_catch_checkpoint(tmp_path):
    """The budget is a count of actions, so one seed gives bit-identical tensors whatever the machine's speed."""
    tensors = []
    for name in ("first", "second"):
        cfg = load_catch_config(None, TINY + [f"run_dir={tmp_path / name}", "total_actions=1500", "seed=3"])
        run = Run(tmp_path / name, tensorboard=False)
        result = CatchTrainer(cfg, run).train()
        assert result["reason"] == "budget" and result["updates"] > 0
        tensors.append(load_checkpoint(run.latest_checkpoint())[0])
    first, second = tensors
    assert first.keys() == second.keys()
    for part in ("network", "target"):
        for key, value in first[part].items():
            assert torch.equal(value, second[part][key]), (part, key)
    assert first["optimizer"]["state"].keys() == second["optimizer"]["state"].keys()
    for index, state in first["optimizer"]["state"].items():
        other = second["optimizer"]["state"][index]
        assert all(torch.equal(value, other[key]) for key, value in state.items() if torch.is_tensor(value))


def test_a_wall_clock_cap_ends_the_run_with_its_reason(tmp_path):
    cfg = load_catch_config(None, TINY + [f"run_dir={tmp_path}", "total_actions=100000000", "max_minutes=0.002"])
    result = CatchTrainer(cfg, Run(tmp_path, tensorboard=False)).train()
    assert result["reason"] == "time" and result["actions"] < 100000000
