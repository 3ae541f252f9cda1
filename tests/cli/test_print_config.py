"""``--print-config`` lists every key of the command's config with the defaults a run really starts from."""

from __future__ import annotations

import pytest

from physlearn.cli.main import main
from physlearn.config import describe
from physlearn.data.generate import DataConfig
from physlearn.experiments.config import CompareConfig
from physlearn.experiments.figure_6_3 import Figure63Config
from physlearn.training.active_config import ActiveConfig
from physlearn.training.catch import CatchConfig
from physlearn.training.predictor import PretrainConfig


@pytest.mark.parametrize(
    "command, config_class",
    [
        (["data", "generate"], DataConfig),
        (["predictor", "pretrain"], PretrainConfig),
        (["agent", "pretrain-catch"], CatchConfig),
        (["train", "separate"], ActiveConfig),
        (["experiment", "compare"], CompareConfig),
        (["experiment", "figure-6-3"], Figure63Config),
    ],
)
def test_print_config_prints_the_config_keys_and_exits_0(capsys, command, config_class):
    assert main([*command, "--print-config"]) == 0
    assert capsys.readouterr().out == "\n".join(describe(config_class)) + "\n"


def test_print_config_shows_active_learnings_own_defaults_inside_the_comparison(capsys):
    """The comparison's active section redeclares the RQN trainer's epsilon and agent sections with other defaults."""
    assert main(["experiment", "compare", "--print-config"]) == 0
    lines = capsys.readouterr().out.splitlines()
    config = CompareConfig()
    start, every = config.active.epsilon.start, config.active.agent.target_update_every
    assert (start, every) == (0.5, 50)
    assert any(line.startswith(f"active.epsilon.start (float, default {start!r})") for line in lines)
    assert any(line.startswith(f"active.agent.target_update_every (int, default {every!r})") for line in lines)
