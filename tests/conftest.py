"""Shared fixtures: one Ray session for the whole test run (ray.init takes seconds)."""

from __future__ import annotations

import os

import pytest

os.environ.setdefault("RAY_DEDUP_LOGS", "0")


@pytest.fixture(scope="session")
def ray_session():
    """A local Ray runtime on 2 CPUs, shared by every test that asks for it."""
    import ray

    if not ray.is_initialized():
        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
    yield ray
    ray.shutdown()


def make_predictor_checkpoint(directory, hidden: int = 8) -> str:
    """An untrained world predictor saved as a checkpoint (active learning needs one to start from)."""
    import torch

    from physlearn.config import config_to_dict
    from physlearn.models.factory import CHECKPOINT_FORMAT, ModelConfig, checkpoint_tensors
    from physlearn.models.lstm import WorldPredictor
    from physlearn.runs import save_checkpoint

    torch.manual_seed(0)
    config = ModelConfig(hidden=hidden)
    meta = {"format": CHECKPOINT_FORMAT, "model": config_to_dict(config), "step": 0}
    return str(
        save_checkpoint(
            directory / "predictor", checkpoint_tensors(WorldPredictor(config), torch.full((4,), 0.25)), meta
        )
    )


@pytest.fixture(scope="session")
def predictor_checkpoint(tmp_path_factory) -> str:
    return make_predictor_checkpoint(tmp_path_factory.mktemp("predictor"))
