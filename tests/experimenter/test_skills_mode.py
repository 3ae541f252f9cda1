"""``action_mode: skills``: the RQN chooses a skill every ``skill_repeat`` actions, in training, in the trial policy
its checkpoint loads as, in the held-out evaluation and in the judge's experimenter section.

The skills here are a test double (:data:`FAKE_SKILLS`), installed in place of :mod:`physlearn.agents.skills`, so
that what each skill does, and when a new one is chosen, can be read off the actions.
"""

import json
import sys
import types

import numpy as np
import pytest
import torch

import physlearn.agents
from physlearn.cli.main import main
from physlearn.config import load_config
from physlearn.envs.episodes import EpisodeBatch
from physlearn.errors import InputError
from physlearn.experimenter import load_policy
from physlearn.experimenter.actions import Choices, HeldChoice, from_meta
from physlearn.experimenter.play import RandomSkillPolicy
from physlearn.runs import load_checkpoint, save_checkpoint
from physlearn.world.constants import ARENA_WIDTH
from physlearn.world.cursor import N_ACTIONS, Action
from physlearn.world.layout import CURSOR

REPEAT = 3
EPISODE_ACTIONS = 8  # three decisions: held for 3, 3 and 2 actions


def _fake_skill_actions(skills: np.ndarray, frames: np.ndarray) -> np.ndarray:
    """wait: NONE; right: +X; centre: towards the arena's middle in x (reads the newest frame); click: CLICK."""
    newest = frames[:, -1] if frames.ndim == 3 else frames
    centre = np.where(newest[:, CURSOR][:, 0] < ARENA_WIDTH / 2, Action.PLUS_X, Action.MINUS_X)
    table = np.array([Action.NONE, Action.PLUS_X, 0, Action.CLICK])
    return np.where(skills == 2, centre, table[skills]).astype(np.int64)


FAKE_SKILLS = types.SimpleNamespace(SKILLS=("wait", "right", "centre", "click"), skill_actions=_fake_skill_actions)


@pytest.fixture
def fake_skills(monkeypatch):
    monkeypatch.setitem(sys.modules, "physlearn.agents.skills", FAKE_SKILLS)
    monkeypatch.setattr(physlearn.agents, "skills", FAKE_SKILLS, raising=False)
    return FAKE_SKILLS


def _set(*items):
    return [word for item in items for word in ("--set", item)]


TINY_SKILLS = [
    "action_mode=skills",
    f"skill_repeat={REPEAT}",
    "episodes=4",
    "worlds=2",
    f"episode_actions={EPISODE_ACTIONS}",
    "learn_start=4",
    "agent.hidden=8",
    "agent.batch_size=4",
    "eval_worlds=2",
    "eval_actions=6",
    "eval_checkpoints=[6]",
]


@pytest.fixture
def skills_run(tmp_path, fake_skills):
    threads = torch.get_num_threads()
    try:
        code = main(["experimenter", "train", "--no-progress", *_set(*TINY_SKILLS, f"run_dir={tmp_path / 'run'}")])
    finally:
        torch.set_num_threads(threads)
    assert code == 0
    return tmp_path / "run"


def test_a_skills_run_learns_per_decision_and_its_checkpoint_plays_primitive_actions(skills_run):
    summary = json.loads((skills_run / "summary.json").read_text())
    decisions_per_episode = -(-EPISODE_ACTIONS // REPEAT)
    assert summary["actions"] == 4 * EPISODE_ACTIONS and summary["decisions"] == 4 * decisions_per_episode
    assert summary["updates"] > 0
    # the evaluation has random skills beside random primitive actions, and every agent's reward and holding share
    evaluation = summary["evaluation"]
    assert set(evaluation) >= {"experimenter", "random", "random_skills", "passive"}
    assert all({"id_progress", "holding_share"} <= set(evaluation[k]) for k in ("experimenter", "random_skills"))
    tensors, meta = load_checkpoint(skills_run / "checkpoints" / "latest.pt")
    assert (meta["action_mode"], meta["skill_repeat"], meta["choices"]) == ("skills", REPEAT, list(FAKE_SKILLS.SKILLS))
    assert tensors["network"]["head.weight"].shape[0] == len(FAKE_SKILLS.SKILLS)

    policy = load_policy(skills_run / "checkpoints" / "latest.pt")
    calls = []
    policy.network.register_forward_hook(lambda module, args, out: calls.append(out.argmax(dim=1).numpy()))
    episode = EpisodeBatch(2, max_actions=None, rng=np.random.default_rng(3))
    obs = episode.begin()
    policy.reset(2)
    for played in range(7):
        actions = policy.act(obs.copy())
        assert actions.dtype == np.int64 and ((0 <= actions) & (actions < N_ACTIONS)).all()
        expected = _fake_skill_actions(calls[-1], obs)  # the skill in force, on the newest frame
        np.testing.assert_array_equal(actions, expected)
        obs = episode.step(actions).obs
    assert len(calls) == 3  # chosen at actions 0, 3 and 6: each held for REPEAT actions


def test_a_choice_is_held_for_repeat_actions_and_steers_on_the_current_frame(fake_skills):
    held = HeldChoice(Choices("skills", 4))
    asked = []

    def choose():
        asked.append(len(asked))
        return np.array([2, 1])  # centre, right

    frames = np.zeros((2, 5, 22), dtype=np.float32)
    frames[0, -1, CURSOR] = (ARENA_WIDTH - 0.5, 2.0)  # right of the middle: centre pushes -X
    actions = [held.act(choose, frames) for _ in range(9)]
    assert asked == [0, 1, 2]  # at actions 0, 4 and 8
    assert all(list(a) == [Action.MINUS_X, Action.PLUS_X] for a in actions)
    held.reset()
    held.act(choose, frames)
    assert asked == [0, 1, 2, 3]  # a new trial chooses at once
    # Random skills: one draw per world every REPEAT actions, so the actions stay one skill's for the whole hold.
    policy = RandomSkillPolicy(Choices("skills", 50), seed=0)
    policy.reset(64)
    first = policy.act(frames[:1].repeat(64, axis=0))
    skills = policy.held.current.copy()
    assert len(set(skills)) > 1 and all((policy.act(frames[:1].repeat(64, axis=0)) == first).all() for _ in range(5))
    assert (policy.held.current == skills).all()


def test_primitive_mode_is_the_six_actions_and_checkpoints_without_a_mode_load_as_primitive():
    choices = Choices()
    assert choices.n == N_ACTIONS and choices.repeat == 1 and choices.decisions(7) == 7
    np.testing.assert_array_equal(choices.actions(np.array([5, 0]), np.zeros((2, 5, 22))), [5, 0])
    assert from_meta({}, "old.pt").mode == "primitive"  # a checkpoint from before action_mode
    assert Choices("primitive", 6).repeat == 1  # skill_repeat means nothing to primitive actions
    with pytest.raises(InputError, match="action_mode"):
        Choices("macros")


def test_a_checkpoint_of_other_skills_is_refused_in_one_line(tmp_path, fake_skills, capsys):
    from physlearn.agents.rqn import RQNetwork
    from physlearn.experimenter.state import CONTEXT_SIZE

    network = RQNetwork(8, CONTEXT_SIZE, 3).state_dict()
    meta = {"kind": "experimenter-agent", "action_mode": "skills", "skill_repeat": 2, "choices": ["a", "b", "c"]}
    path = save_checkpoint(tmp_path / "other", {"network": network}, meta)
    with pytest.raises(InputError, match="was trained on the choices"):
        load_policy(path)
    path = save_checkpoint(tmp_path / "short", {"network": network}, {**meta, "choices": list(FAKE_SKILLS.SKILLS)})
    with pytest.raises(InputError, match="gives 3 Q-values, expected 4"):
        load_policy(path)


def test_the_judges_experimenter_section_passes_the_action_mode_to_training():
    from physlearn.config_files import resolve_config_path
    from physlearn.judge.config import JudgeConfig
    from physlearn.judge.pretraining import experimenter_training

    overrides = ["experimenter.action_mode=skills", "experimenter.skill_repeat=4"]
    config = load_config(JudgeConfig, resolve_config_path("judge"), overrides)
    spec = next(s for s in config.agents if s.kind == "experimenter")
    training = experimenter_training(config, spec, [], config.root)
    assert (training.action_mode, training.skill_repeat) == ("skills", 4)
    default = load_config(JudgeConfig, resolve_config_path("judge"), [])
    assert (default.experimenter.action_mode, default.experimenter.skill_repeat) == ("skills", 6)
    # the verdict's random-skills baseline plays the experimenters' own skill_repeat
    assert [s.skill_repeat for s in default.agents if s.kind == "random_skills"] == [6]


def test_the_real_skills_are_the_choices_and_give_primitive_actions():
    from physlearn.agents import skills

    choices = Choices("skills", 4)
    assert choices.names == skills.SKILLS and choices.n == len(skills.SKILLS)
    policy = RandomSkillPolicy(choices, seed=2)
    episode = EpisodeBatch(6, max_actions=None, rng=np.random.default_rng(2))
    obs = episode.begin()
    policy.reset(6)
    for _ in range(12):
        actions = policy.act(obs.copy())
        assert actions.dtype == np.int64 and ((0 <= actions) & (actions < N_ACTIONS)).all()
        obs = episode.step(actions).obs
