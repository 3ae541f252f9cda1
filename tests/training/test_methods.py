"""Active-learning methods are rows of one table; adding a row adds a method."""

from __future__ import annotations

import dataclasses

import pytest
from _argv import TINY_ACTIVE

from physlearn.config import load_config
from physlearn.errors import InputError
from physlearn.experimenter.rewards import REWARD_KINDS
from physlearn.methods import EXPERIMENTER_METHODS, METHOD_SPECS, METHODS, MethodSpec, Phase
from physlearn.training.active import ActiveConfig, ActiveTrainer


def test_every_method_is_a_row_and_declares_who_plays_and_learns():
    # The dissertation's order (5.1, 5.2), the information-gain agent, the catch control, the baselines, the general
    # arm.
    assert METHODS == ("separate", "concurrent", "infogain", "catch", "random", "passive", "general")
    active = {name: METHOD_SPECS[name] for name in METHODS}
    assert {name: spec.policy for name, spec in active.items()} == {
        "concurrent": "rqn",
        "separate": "rqn",
        "infogain": "rqn",
        "catch": "rqn",
        "random": "random",
        "passive": "passive",
        "general": "random",
    }
    assert [name for name, spec in active.items() if spec.worlds != "own"] == ["general"]
    assert [name for name, spec in active.items() if spec.agent_learns] == ["separate", "concurrent", "infogain"]
    assert all(any(phase.predictor_learns for phase in spec.phases) for spec in active.values())
    # The experimenter's rows: one a reward kind, the RQN learning, the learner frozen.
    assert [METHOD_SPECS[name].signal for name in EXPERIMENTER_METHODS] == list(REWARD_KINDS)
    assert all(METHOD_SPECS[name].agent_learns for name in EXPERIMENTER_METHODS)
    assert not any(p.predictor_learns for name in EXPERIMENTER_METHODS for p in METHOD_SPECS[name].phases)
    assert (
        METHOD_SPECS["separate"].resolve_signal("auto") == "loss"
        and METHOD_SPECS["concurrent"].resolve_signal("auto") == "loss_drop"
        and METHOD_SPECS["infogain"].resolve_signal("auto") == "info_gain"
    )
    with pytest.raises(InputError, match="frozen predictor"):
        METHOD_SPECS["separate"].resolve_signal("loss_drop")


def test_a_new_row_is_a_new_method(tmp_path, predictor_checkpoint, monkeypatch):
    # The catch agent playing on without learning and without intrinsic reward (issue 9's `catch` arm).
    row = MethodSpec(
        "catch",
        player="agent",
        signal=None,
        phases=(Phase("play", predictor_learns=True, agent_learns=False, intrinsic_reward=False),),
    )
    monkeypatch.setitem(METHOD_SPECS, "catch", row)
    base = load_config(
        ActiveConfig,
        None,
        [
            f"predictor.checkpoint={predictor_checkpoint}",
            *TINY_ACTIVE,
            "frames=3000",
            "eval_every=1500",
        ],
    )
    config = dataclasses.replace(base, method="catch", run_dir=str(tmp_path / "catch"))
    trainer = ActiveTrainer.from_config(config, run=None)
    versions = []
    trainer.loop.on_chunk = lambda program, chunk: versions.append(chunk.version)
    result = trainer.train()
    assert result.progress.frames >= 3000 and result.counters.updates == 0 and result.progress.agent_frames == 0
    assert min(versions) >= 0  # the agent's published weights played, though it never learnt
    assert len(trainer.replay) == 0  # nothing is kept for a learner that does not learn
