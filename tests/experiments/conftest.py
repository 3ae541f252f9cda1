"""Fixtures for active-learning tests: an untrained predictor checkpoint."""

from __future__ import annotations

import pytest
import torch

from physlearn.config import config_to_dict
from physlearn.models.predictor import CHECKPOINT_FORMAT, ModelConfig, WorldPredictor, checkpoint_tensors
from physlearn.runs import save_checkpoint


def make_predictor_checkpoint(directory, hidden: int = 8) -> str:
    torch.manual_seed(0)
    config = ModelConfig(hidden=hidden)
    meta = {"format": CHECKPOINT_FORMAT, "model": config_to_dict(config), "step": 0}
    return str(save_checkpoint(directory / "predictor", checkpoint_tensors(WorldPredictor(config), torch.full((4,), 0.25)), meta))


@pytest.fixture(scope="session")
def predictor_checkpoint(tmp_path_factory) -> str:
    return make_predictor_checkpoint(tmp_path_factory.mktemp("predictor"))
