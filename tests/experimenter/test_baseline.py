"""The passive-twin baseline (``reward.baseline: passive``): the twin plays the agent world's setup from its start
with the cursor at rest, and what is paid is the agent world's signal minus the twin's."""

import numpy as np
import pytest

from physlearn.agents.skills import skill_index
from physlearn.cli.main import main
from physlearn.config import load_config
from physlearn.experimenter.config import ExperimenterConfig
from physlearn.experimenter.train import ExperimenterTrainer
from physlearn.judge.policies import AgentSpec, check_specs
from physlearn.world.cursor import Action
from physlearn.world.layout import HELD, puck_view

SMALL = ["worlds=2", "learn_start=100000", "agent.hidden=8", "threads=1", "episodes=2"]
#: A skills-mode agent that grabs puck A and brings it to B: its frames differ from the twin's.
GRAB_PLAN = ["reach_A"] * 3 + ["bring_to_B"] * 3 + ["release"] * 2
SKILL_REPEAT = 6


def trainer(*overrides: str) -> ExperimenterTrainer:
    return ExperimenterTrainer(load_config(ExperimenterConfig, None, [*SMALL, *overrides]))


def spy(trainer: ExperimenterTrainer) -> dict[str, list]:
    """Record, each action, the agent worlds' and the twins' frames and the raw, twin and paid rewards; and each
    decision what went to the replay."""
    seen: dict[str, list] = {"agent": [], "twin": [], "signal": [], "twin_reward": [], "paid": [], "replay": []}
    twin, replay = trainer.twin, trainer.agent.replay
    pay, rewards, add = twin.pay, twin.rewards, replay.add

    def rewards_spy():
        out = rewards()
        seen["twin_reward"].append(out.copy())
        seen["agent"].append(trainer.episode.obs.copy())
        seen["twin"].append(twin.obs.copy())
        return out

    def pay_spy(signal):
        seen["signal"].append(np.array(signal, dtype=float))
        paid = pay(signal)
        seen["paid"].append(paid.copy())
        return paid

    def add_spy(stream, actions, rewards, *args):
        seen["replay"].append(np.array(rewards))
        return add(stream, actions, rewards, *args)

    twin.rewards, twin.pay, replay.add = rewards_spy, pay_spy, add_spy
    return seen


def always(trainer: ExperimenterTrainer, plan: list[int]) -> None:
    """Make the RQN choose ``plan[decision]`` in every world (the last one after the plan ends)."""
    decisions = iter(plan)
    last = [plan[-1]]

    def act(states, epsilon):
        last[0] = next(decisions, last[0])
        return np.full(len(states), last[0], dtype=np.int64)

    trainer.act = act


@pytest.mark.parametrize("noisy", [[], ["noisy_tv.puck=1"]], ids=["reference", "noisy_tv"])
def test_a_passive_agent_is_paid_exactly_nothing_and_its_twin_sees_its_frames(noisy):
    t = trainer("reward.baseline=passive", "episode_actions=30", *noisy)
    always(t, [int(Action.NONE)])
    seen = spy(t)
    metrics = t.play_round()
    signal = np.array(seen["signal"])
    assert np.abs(signal).sum() > 0.5  # the learner learns from watching: the raw signal pays
    assert np.array_equal(np.array(seen["paid"]), np.zeros_like(signal))  # every action, every world: exactly 0
    # Same setup, same start, the same kicks in lockstep with the noisy TV on: the twin's frames are the agent's.
    assert np.array_equal(np.array(seen["twin"]), np.array(seen["agent"]))
    assert metrics["experimenter/reward_per_episode"] == 0.0
    assert metrics["experimenter/signal_per_episode"] == metrics["experimenter/twin_reward_per_episode"] > 0
    if noisy:  # the kicks did move the twin's world: it is not the reference world's
        reference = trainer("reward.baseline=passive", "episode_actions=30")
        always(reference, [int(Action.NONE)])
        frames = spy(reference)
        reference.play_round()
        assert not np.allclose(np.array(frames["twin"]), np.array(seen["twin"]))


def test_a_moving_agent_is_paid_its_signal_less_the_twins():
    t = trainer("reward.baseline=passive", "action_mode=skills", f"skill_repeat={SKILL_REPEAT}", "episode_actions=48")
    always(t, [skill_index(name) for name in GRAB_PLAN])
    seen = spy(t)
    metrics = t.play_round()
    signal, twin, paid = (np.array(seen[k]) for k in ("signal", "twin_reward", "paid"))
    agent_frames, twin_frames = np.array(seen["agent"]), np.array(seen["twin"])
    held = agent_frames[..., HELD].max(axis=(2, 3)) > 0.5  # (actions, worlds): the agent held a puck
    assert held.any(axis=0).all() and not twin_frames[..., HELD].any()
    assert np.abs(puck_view(agent_frames) - puck_view(twin_frames)).max() > 0.1  # it moved its pucks
    assert np.array_equal(paid, signal - twin)
    assert np.abs(paid - signal).max() > 0.01  # the twin earned something: what is paid is not the raw signal
    # What the RQN learns from: each decision's paid reward, the sum over the skill's actions.
    per_decision = paid.reshape(-1, SKILL_REPEAT, paid.shape[1]).sum(axis=1)
    assert np.allclose(np.array(seen["replay"]), per_decision)
    assert metrics["experimenter/reward_per_episode"] == pytest.approx(paid.sum(axis=0).mean())
    assert metrics["experimenter/twin_reward_per_episode"] == pytest.approx(twin.sum(axis=0).mean())
    assert metrics["experimenter/signal_per_episode"] == pytest.approx(signal.sum(axis=0).mean())


def test_with_no_baseline_no_twin_is_built_and_the_agent_worlds_play_as_with_one():
    """With no RQN updates the actions depend on the seed only, so the agent worlds' play, and their raw signal,
    are the same with and without the twin: it draws nothing from the trainer's streams."""
    plain, twinned = trainer("episode_actions=12"), trainer("episode_actions=12", "reward.baseline=passive")
    assert plain.twin is None and twinned.twin is not None
    for _ in range(2):
        a, b = plain.play_round(), twinned.play_round()
        assert "experimenter/twin_reward_per_episode" not in a
        assert a["experimenter/reward_per_episode"] == b["experimenter/signal_per_episode"]
        assert a["experimenter/force_accuracy_at_end"] == b["experimenter/force_accuracy_at_end"]


def test_the_baseline_is_a_config_key_and_a_bad_one_is_one_line_and_exit_2(tmp_path, capsys):
    assert main(["experimenter", "train", "--print-config"]) == 0
    out = capsys.readouterr().out
    assert "reward.baseline = 'none' (str, default 'none')" in out
    assert main(["experimenter", "train", "--set", "reward.baseline=foo", "--set", f"run_dir={tmp_path}"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "reward.baseline" in err and "Traceback" not in err


def test_the_judge_refuses_a_bad_reward_baseline_naming_it(tmp_path, capsys):
    check_specs([AgentSpec(name="x", kind="experimenter", reward_baseline="passive")])
    with pytest.raises(Exception, match=r"agents\[0\]\.reward_baseline: 'foo': choose from none, passive"):
        check_specs([AgentSpec(name="x", kind="experimenter", reward_baseline="foo")])
    run_dir = tmp_path / "run"
    spec = "agents=[{name: x, kind: experimenter, reward_baseline: foo}]"
    assert main(["experiment", "judge", "--set", f"run_dir={run_dir}", "--set", spec]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "agents[0].reward_baseline" in err and not run_dir.exists()
    spec = "agents=[{name: x, kind: random, reward_baseline: passive}]"  # only an experimenter trained in the run
    assert main(["experiment", "judge", "--set", f"run_dir={run_dir}", "--set", spec]) == 2
    assert "agents[0].reward" in capsys.readouterr().err


def test_the_judge_passes_the_agents_baseline_into_its_training(tmp_path):
    from physlearn.judge.config import JudgeConfig
    from physlearn.judge.pretraining import experimenter_training

    config = load_config(JudgeConfig, None, [])
    plain = experimenter_training(config, AgentSpec(name="x", kind="experimenter"), [], tmp_path)
    twinned = experimenter_training(
        config, AgentSpec(name="x", kind="experimenter", reward_baseline="passive"), [], tmp_path
    )
    assert (plain.reward.baseline, twinned.reward.baseline) == ("none", "passive")
    assert twinned.reward.kind == plain.reward.kind  # the baseline changes nothing else
