"""``device: auto | cpu | cuda`` and learner threads: what resolves to what, and what stays on the CPU."""

from __future__ import annotations

import pytest
import torch

from physlearn.agents.config import AgentConfig
from physlearn.agents.dqn import DQNLearner
from physlearn.cli.main import main
from physlearn.devices import cpu_copy, ray_gpu_request, resolve_device
from physlearn.errors import InputError
from physlearn.models.factory import ModelConfig
from physlearn.models.lstm import WorldPredictor
from physlearn.runs import Run
from physlearn.training.catch import CatchTrainer, load_catch_config
from physlearn.training.intrinsic import OnlinePredictor


def test_auto_takes_the_gpu_only_when_torch_sees_one(monkeypatch):
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    assert resolve_device("auto") == torch.device("cpu")
    assert resolve_device("cpu") == torch.device("cpu")
    monkeypatch.setattr(torch.cuda, "is_available", lambda: True)
    assert resolve_device("auto") == torch.device("cuda")


def test_cuda_without_a_gpu_and_unknown_names_are_bad_input(monkeypatch):
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    with pytest.raises(InputError, match="device: cuda asked for, but torch sees no GPU"):
        resolve_device("cuda")
    with pytest.raises(InputError, match="predictor.device: 'tpu' is not one of auto, cpu, cuda"):
        resolve_device("tpu", "predictor.device")


def test_cuda_on_the_command_line_without_a_gpu_is_one_line_and_exit_2(monkeypatch, tmp_path, capsys):
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    code = main(["agent", "pretrain-catch", "--serial", "--set", "device=cuda", "--set", f"run_dir={tmp_path}"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and "cuda asked for" in err[0]


def test_published_weights_and_saved_state_are_cpu_copies():
    learner = DQNLearner(AgentConfig(hidden=5), seed=0, device="cpu")
    weights = learner.get_weights()
    assert all(t.device.type == "cpu" for t in weights.values())
    weights["head.bias"] += 1.0  # a copy: the learner's network is untouched
    assert not torch.equal(weights["head.bias"], learner.network.state_dict()["head.bias"])
    state = learner.get_state()
    other = DQNLearner(AgentConfig(hidden=5), seed=1, device="cpu")
    other.set_state(state)
    assert torch.equal(other.network.state_dict()["head.weight"], learner.network.state_dict()["head.weight"])


def test_cpu_copy_reaches_into_optimiser_state():
    model = WorldPredictor(ModelConfig(hidden=4))
    online = OnlinePredictor(model, torch.full((4,), 0.25), lr=1e-3, batch_size=4, device="cpu")
    online.train(torch.rand(8, 5, 22).numpy(), torch.rand(8, 16).numpy())
    state = online.get_state()
    moments = state["optimizer"]["state"][0]["exp_avg"]
    assert moments.device.type == "cpu"
    assert moments.data_ptr() != online.optimizer.state_dict()["state"][0]["exp_avg"].data_ptr()
    assert cpu_copy({"n": 3, "xs": [{"t": torch.ones(1)}]})["xs"][0]["t"].device.type == "cpu"


def test_learner_threads_come_from_the_config(tmp_path):
    before = torch.get_num_threads()
    try:
        cfg = load_catch_config(
            None, ["serial=true", "threads=2", "agent.hidden=4", "rollout.worlds_per_worker=2", f"run_dir={tmp_path}"]
        )
        CatchTrainer(cfg, Run(tmp_path, tensorboard=False))
        assert torch.get_num_threads() == 2
    finally:
        torch.set_num_threads(before)


def test_ray_tasks_ask_for_a_gpu_only_when_their_learner_uses_one(ray_session):
    assert ray_session.cluster_resources().get("GPU", 0) == 0  # the tests' runtime: 2 CPUs, no GPU
    assert ray_gpu_request("cpu") == {}
    assert ray_gpu_request("auto", 0.5) == {}
    with pytest.raises(InputError, match="active.device: cuda asked for, but the Ray cluster has no GPU"):
        ray_gpu_request("cuda", 0.5, "active.device")
