"""``question_frame: canonical``: the experimenter sees a force question's pair as A and B, and its skills act on the
pucks they stand for; in training, in the trial policy, in the held-out evaluation and in the judge."""

import json

import numpy as np
import pytest
import torch

from physlearn.agents.skills import SKILLS, skill_actions, skill_index
from physlearn.cli.main import main
from physlearn.config import load_config
from physlearn.envs.episodes import EpisodeBatch
from physlearn.errors import InputError
from physlearn.experimenter import load_policy
from physlearn.experimenter.actions import Choices
from physlearn.experimenter.agent import ExperimenterWorlds
from physlearn.experimenter.config import ExperimenterConfig
from physlearn.experimenter.frame import (
    CANONICAL,
    IDENTITY,
    NO_FRAME,
    inverse,
    puck_order,
    relabel_frames,
    relabel_latent,
    world_skills,
)
from physlearn.experimenter.learner import LearnerConfig, load_learner
from physlearn.experimenter.policy import ExperimenterPolicy
from physlearn.experimenter.questions import FORCE_QUESTIONS, MASS, QUESTION_CODE_SIZE
from physlearn.experimenter.train import ExperimenterTrainer
from physlearn.judge.policies import AgentSpec, build_policy
from physlearn.models.world_latent import LATENT_SIZE, setup_latent
from physlearn.runs import load_checkpoint, save_checkpoint
from physlearn.world.constants import PUCK_NAMES
from physlearn.world.layout import CURSOR, FRAME_SIZE, HELD
from physlearn.world.setups import PAIRS, WorldSetup, random_setup
from physlearn.world.start_states import StartState, sample_start

CD = "force:CD"
AB = "force:AB"
CD_ORDER = (2, 3, 0, 1)  # the RQN's A, B, C, D are the world's C, D, A, B


def relabelled_setup(setup: WorldSetup, order) -> WorldSetup:
    """The world whose puck k is ``setup``'s puck ``order[k]``, built from the strength matrix (not the module)."""
    matrix = setup.strength_matrix[np.ix_(order, order)]
    heavy = "same" if setup.heavy == "same" else PUCK_NAMES[list(order).index(PUCK_NAMES.index(setup.heavy))]
    return WorldSetup(tuple(float(matrix[i, j]) for i, j in PAIRS), heavy)


def relabelled_start(start: StartState, order) -> StartState:
    return StartState(start.pos[list(order)], start.vel[list(order)])


def test_the_order_puts_the_asked_pair_first_and_others_keep_theirs():
    assert puck_order(CD, CANONICAL) == CD_ORDER
    assert puck_order("force:BD", CANONICAL) == (1, 3, 0, 2)
    assert puck_order(AB, CANONICAL) == puck_order(MASS, CANONICAL) == puck_order(None, CANONICAL) == IDENTITY
    assert puck_order(CD, NO_FRAME) == IDENTITY
    with pytest.raises(InputError, match="question_frame: 'sideways' is not a question frame"):
        puck_order(CD, "sideways")


def test_relabelling_then_its_inverse_is_the_identity_and_relabelling_moves_the_pucks():
    rng = np.random.default_rng(0)
    frames = rng.normal(size=(5, FRAME_SIZE))
    z = rng.normal(size=LATENT_SIZE)
    for question in FORCE_QUESTIONS[1:]:
        order = puck_order(question, CANONICAL)
        back = inverse(order)
        np.testing.assert_array_equal(relabel_frames(relabel_frames(frames, order), back), frames)
        np.testing.assert_array_equal(relabel_latent(relabel_latent(z, order), back), z)
        skills = np.arange(len(SKILLS))
        there = world_skills(skills, [order] * len(SKILLS))
        np.testing.assert_array_equal(world_skills(there, [back] * len(SKILLS)), skills)
        seen = relabel_frames(frames, order)
        assert not np.array_equal(seen, frames) and np.array_equal(seen[:, CURSOR], frames[:, CURSOR])
        assert not np.array_equal(there, skills)


def test_z_relabelled_is_the_relabelled_setups_z():
    rng = np.random.default_rng(1)
    for _ in range(20):
        setup = random_setup(rng, True)
        for question in FORCE_QUESTIONS:
            order = puck_order(question, CANONICAL)
            expected = setup_latent(relabelled_setup(setup, order))
            np.testing.assert_array_equal(relabel_latent(setup_latent(setup), order), expected)


def test_a_world_asked_cd_is_seen_as_the_relabelled_world_asked_ab():
    """Both worlds played together, each skill chosen as the RQN's in its frame: the states agree at every action
    (the noise-free learner treats relabelled pucks alike), and a held puck's flag moves with it."""
    setup = WorldSetup.parse([3, 0, -3, 3, 0, -3, "C"])
    start = sample_start(np.random.default_rng(3))
    episode = EpisodeBatch(2, max_actions=None)
    obs = episode.begin([setup, relabelled_setup(setup, CD_ORDER)], [start, relabelled_start(start, CD_ORDER)])
    worlds = ExperimenterWorlds(load_learner(LearnerConfig()), 2, 14, CANONICAL)
    worlds.begin(obs, [CD, AB])
    held = 0
    for action in range(14):
        states = worlds.states(obs)
        np.testing.assert_allclose(states[0], states[1], atol=1e-5)
        code = states[0, 0, FRAME_SIZE : FRAME_SIZE + QUESTION_CODE_SIZE]
        assert code.argmax() == 1 + FORCE_QUESTIONS.index(AB)  # told force:AB
        chosen = "reach_A" if action < 6 else "throw_at_B" if action < 10 else "wait"
        acting = worlds.world_choices(np.full(2, skill_index(chosen)), skills=True)
        obs = episode.step(skill_actions(acting, obs)).obs
        worlds.observe(obs)
        held += int((obs[0][:, HELD] > 0.5).sum())
    assert held > 0  # the world's C was grabbed: the held columns were relabelled too
    assert not np.allclose(obs[0], obs[1])  # the worlds' own frames differ: the agreement is the frame's


def test_reach_a_under_cd_acts_as_reach_c_in_the_trial_policy():
    class Picks(torch.nn.Module):
        """A network whose greedy choice is always one skill."""

        def __init__(self, skill):
            super().__init__()
            self.skill = skill

        def forward(self, states):
            q = torch.zeros(len(states), len(SKILLS))
            q[:, self.skill] = 1.0
            return q

    episode = EpisodeBatch(3, max_actions=None, rng=np.random.default_rng(4))
    obs = episode.begin()
    learner = load_learner(LearnerConfig())
    policy = ExperimenterPolicy(
        Picks(skill_index("reach_A")), learner, 8, directed=True, choices=Choices("skills", 2), frame=CANONICAL
    )
    policy.reset(3, [CD, MASS, "force:BD"])
    actions = policy.act(obs.copy())
    expected = skill_actions(np.array([skill_index(s) for s in ("reach_C", "reach_A", "reach_B")]), obs)
    np.testing.assert_array_equal(actions, expected)
    np.testing.assert_array_equal(policy.held.current, [skill_index(s) for s in ("reach_C", "reach_A", "reach_B")])


TINY = [
    "episodes=4",
    "worlds=2",
    "episode_actions=4",
    "learn_start=4",
    "agent.hidden=8",
    "agent.batch_size=4",
    "eval_worlds=2",
    "eval_actions=4",
    "eval_checkpoints=[4]",
    "questions=random",
    "action_mode=skills",
    "skill_repeat=2",
]


def test_a_canonical_checkpoint_says_so_and_the_judge_plays_it_canonical(tmp_path, capsys):
    run = tmp_path / "run"
    threads = torch.get_num_threads()
    try:
        overrides = [*TINY, "question_frame=canonical", f"run_dir={run}"]
        assert main(["experimenter", "train", "--no-progress", *[w for o in overrides for w in ("--set", o)]]) == 0
    finally:
        torch.set_num_threads(threads)
    checkpoint = run / "checkpoints" / "latest.pt"
    _, meta = load_checkpoint(checkpoint)
    assert meta["question_frame"] == CANONICAL and meta["config"]["question_frame"] == CANONICAL
    assert "experimenter" in json.loads((run / "summary.json").read_text())["evaluation"]
    config = load_config(ExperimenterConfig, None, [*TINY, "question_frame=canonical", f"run_dir={run}"])
    assert ExperimenterTrainer(config).policy().frame == CANONICAL  # what the held-out evaluation plays
    policy = build_policy(AgentSpec("xp", "experimenter", str(checkpoint)), 0)
    assert policy.frame == CANONICAL
    episode = EpisodeBatch(2, max_actions=None, rng=np.random.default_rng(5))
    obs = episode.begin()
    policy.reset(2, [CD, MASS])
    policy.act(obs.copy())
    assert policy.worlds.orders == [CD_ORDER, IDENTITY]
    # A checkpoint from before the key is played in the world's labels; an unknown frame is refused in one line.
    tensors, _ = load_checkpoint(checkpoint)
    old = {k: v for k, v in meta.items() if k != "question_frame"}
    assert load_policy(save_checkpoint(tmp_path / "old", tensors, old)).frame == NO_FRAME
    with pytest.raises(InputError, match="'sideways' is not a question frame"):
        load_policy(save_checkpoint(tmp_path / "odd", tensors, {**meta, "question_frame": "sideways"}))
    capsys.readouterr()
    assert main(["experimenter", "train", "--set", "question_frame=sideways", "--set", f"run_dir={tmp_path}"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("physlearn experimenter: error: question_frame:") and "\n" not in err


@pytest.mark.parametrize("question", FORCE_QUESTIONS)
def test_every_force_question_is_told_as_ab(question):
    worlds = ExperimenterWorlds(load_learner(LearnerConfig()), 1, 4, CANONICAL)
    worlds.begin(EpisodeBatch(1, max_actions=None, rng=np.random.default_rng(6)).begin(), [question])
    code = worlds.context()[0, :QUESTION_CODE_SIZE]
    assert code.argmax() == 1 + FORCE_QUESTIONS.index(AB) and code.sum() == 1
    assert worlds.orders[0][:2] == PAIRS[FORCE_QUESTIONS.index(question)]
