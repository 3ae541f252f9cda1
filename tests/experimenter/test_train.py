"""`physlearn experimenter train` end to end on a tiny budget, the trial policy it saves, the held-out split, and
the noisy-TV variant."""

import json
from collections import Counter

import numpy as np
import pytest
import torch

from physlearn.agents.config import AgentConfig
from physlearn.agents.dqn import DQNLearner, load_learner_checkpoint
from physlearn.cli.main import main
from physlearn.envs.episodes import EpisodeBatch
from physlearn.errors import InputError
from physlearn.experimenter import load_policy
from physlearn.experimenter.noisy_tv import NoisyTVConfig, NoisyTVWorlds, install, noisy_tv_share
from physlearn.experimenter.play import HELD_OUT_RULE, draw_questions, draw_setups, is_held_out
from physlearn.experimenter.questions import QUESTIONS
from physlearn.experimenter.state import CONTEXT_SIZE
from physlearn.inference.factory import READING_VERSION
from physlearn.observer.hypotheses import full_space
from physlearn.runs import load_checkpoint, save_checkpoint
from physlearn.world.constants import FRAMES_PER_ACTION
from physlearn.world.cursor import N_ACTIONS, Action
from physlearn.world.layout import CURSOR, HELD, POS, puck_view
from physlearn.world.setups import HEAVY_CHOICES
from physlearn.world.simulator import BatchedWorlds
from physlearn.world.start_states import sample_start

TINY = [
    "episodes=8",
    "worlds=4",
    "episode_actions=8",
    "learn_start=16",
    "agent.hidden=8",
    "agent.batch_size=16",
    "eval_worlds=2",
    "eval_actions=8",
    "eval_checkpoints=[4,8]",
    "questions=random",
]


def set_args(overrides):
    return [word for item in overrides for word in ("--set", item)]


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    run_dir = tmp_path_factory.mktemp("experimenter") / "run"
    threads = torch.get_num_threads()
    try:
        code = main(["experimenter", "train", "--no-progress", *set_args([*TINY, f"run_dir={run_dir}"])])
    finally:
        torch.set_num_threads(threads)
    assert code == 0
    return run_dir


def test_train_writes_curves_a_checkpoint_and_the_held_out_evaluation(trained):
    lines = [json.loads(line) for line in (trained / "metrics.jsonl").read_text().splitlines()]
    assert [line["step"] for line in lines] == [4, 8]  # one line a round of 4 episodes
    assert all(0 <= line["experimenter/force_accuracy_at_end"] <= 1 for line in lines)
    assert "experimenter/reward_per_episode" in lines[0] and list(trained.glob("events.out.tfevents*"))
    summary = json.loads((trained / "summary.json").read_text())
    assert summary["episodes"] == 8 and summary["updates"] > 0
    assert set(summary["evaluation"]) >= {"experimenter", "random", "passive"}
    assert set(summary["evaluation"]["random"]["curve"]) == {"4", "8"}
    # The agent checkpoint format: an RQN learner of the run's shape (with the context) loads it.
    learner = DQNLearner(AgentConfig(hidden=8), context=CONTEXT_SIZE)
    meta = load_learner_checkpoint(learner, trained / "checkpoints" / "latest.pt")
    assert meta["kind"] == "experimenter-agent" and meta["context"] == CONTEXT_SIZE
    with pytest.raises(InputError, match="inputs per frame"):
        load_learner_checkpoint(DQNLearner(AgentConfig(hidden=8)), trained / "checkpoints" / "latest.pt")


def test_the_trained_policy_plays_trials_from_its_own_prior(trained):
    policy = load_policy(trained / "checkpoints" / "latest.pt")
    assert isinstance(policy.name, str) and "id_progress" in policy.name
    rng = np.random.default_rng(5)
    episode = EpisodeBatch(3, max_actions=None, rng=rng)
    obs = episode.begin()
    policy.reset(3, ["mass", "force:AB", None])
    for _ in range(4):
        actions = policy.act(obs.copy())
        assert actions.dtype == np.int64 and actions.shape == (3,) and ((0 <= actions) & (actions < N_ACTIONS)).all()
        obs = episode.step(actions).obs
    seen = [inference.frames_seen for inference in policy.worlds.inferences]
    assert seen == [5 * 4] * 3  # the opening and three actions' frames, each once
    policy.reset(2, None)  # a new trial: every world's learner from the prior
    policy.act(obs[:2, -1])  # one frame per world is taken too
    assert [inference.frames_seen for inference in policy.worlds.inferences] == [1, 1]


def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys):
    assert main(["experimenter", "train", "--set", "questions=force:AE", "--set", f"run_dir={tmp_path}"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("physlearn experimenter: error: questions:") and "\n" not in err
    catch = save_checkpoint(
        tmp_path / "catch",
        {"network": DQNLearner(AgentConfig(hidden=8)).get_weights()},
        {"kind": "catch-agent", "step": 0},
    )
    with pytest.raises(InputError, match="not an experimenter checkpoint"):
        load_policy(catch)


def test_training_never_draws_a_held_out_setup():
    rng = np.random.default_rng(0)
    assert not any(is_held_out(s, 5) for s in draw_setups(rng, 200, 5, held_out=False))
    assert all(is_held_out(s, 5) for s in draw_setups(rng, 20, 5, held_out=True))


def test_random_questions_ask_mass_half_the_time_as_the_judge_does():
    """Uniform over the seven questions would ask mass one time in seven; the judge asks it every other trial."""
    drawn = Counter(draw_questions("random", 6000, np.random.default_rng(0)))
    assert set(drawn) == set(QUESTIONS)
    assert 0.47 < drawn["mass"] / 6000 < 0.53
    pairs = [drawn[q] / 6000 for q in QUESTIONS if q != "mass"]
    assert min(pairs) > 0.07 and max(pairs) < 0.097  # 1/12 each
    assert draw_questions("force:BD", 3, np.random.default_rng(0)) == ["force:BD"] * 3


def test_held_out_and_training_setups_each_hold_every_heavy_puck_and_force():
    """Every 5th setup in the 3,645's order would hold out only puck-A-heavy setups (the heavy puck is that order's
    fastest index over five choices), leaving training none."""
    space = full_space().setups
    for every in (2, 5, 10):
        held = [s for s in space if is_held_out(s, every)]
        trained = [s for s in space if not is_held_out(s, every)]
        assert abs(len(held) - len(space) / every) <= 1
        for setups in (held, trained):
            heavy = Counter(s.heavy for s in setups)
            assert set(heavy) == set(HEAVY_CHOICES)
            assert max(heavy.values()) / min(heavy.values()) < 1.35
            for pair in range(6):
                assert len({s.strengths[pair] for s in setups}) == 3


def test_the_noisy_tv_kicks_one_puck_only_when_asked():
    def trajectory(config):
        episode = EpisodeBatch(2, max_actions=None, rng=np.random.default_rng(3))
        install(episode, config)
        frames = [episode.begin().copy()]
        frames += [episode.step(np.full(2, int(Action.NONE))).obs.copy() for _ in range(6)]
        return type(episode.simulator), np.concatenate(frames, axis=1)

    kind, reference = trajectory(NoisyTVConfig())
    assert kind is BatchedWorlds  # off by default: the reference world
    kind, noisy = trajectory(NoisyTVConfig(puck=2, impulse=0.3, seed=1))
    assert kind is NoisyTVWorlds
    moved = np.abs(puck_view(noisy) - puck_view(reference)).max(axis=(0, 1, 3))
    assert moved[2] > 0.1  # the kicked puck
    assert np.array_equal(trajectory(NoisyTVConfig(puck=2, impulse=0.3, seed=1))[1], noisy)  # seeded


def test_noisy_tv_share_counts_holding_or_near_frames():
    frames = np.zeros((4, 22))
    puck_view(frames)[:, :, POS] = [[1.0, 1.0], [5.0, 3.0], [3.0, 2.0], [1.0, 3.0]]
    frames[:, CURSOR] = [[5.0, 3.0], [5.5, 3.0], [1.0, 1.0], [1.0, 1.0]]  # near B, near B, on A, on A
    frames[3, HELD] = [0, 1, 0, 0]  # the last frame holds B (far from the cursor's record)
    assert noisy_tv_share(frames, puck=1) == pytest.approx(0.75)
    assert noisy_tv_share(frames, puck=0) == pytest.approx(0.5)
    assert FRAMES_PER_ACTION == 5 and sample_start  # the engine's action length the policy's state assumes


def test_evaluate_replays_the_held_out_evaluation_of_a_checkpoint(trained, capsys):
    checkpoint = str(trained / "checkpoints" / "latest.pt")
    args = ["--set", "eval_worlds=2", "--set", "eval_actions=4", "--set", "eval_checkpoints=[4]"]
    assert main(["experimenter", "evaluate", checkpoint, *args]) == 0
    evaluation = json.loads(capsys.readouterr().out.strip().splitlines()[-1])["evaluation"]
    assert set(evaluation) == {"experimenter", "random", "passive"}
    assert evaluation["passive"]["holding_share"] == 0.0  # the cursor never moves, so it never holds
    assert list(evaluation["random"]["curve"]) == ["4"]


def test_the_checkpoint_records_its_held_out_rule_and_reading_and_evaluate_refuses_another_split(
    trained, tmp_path, capsys
):
    tensors, meta = load_checkpoint(trained / "checkpoints" / "latest.pt")
    assert meta["held_out_rule"] == HELD_OUT_RULE and meta["reading_version"] == READING_VERSION
    other = save_checkpoint(tmp_path / "other", tensors, {**meta, "held_out_rule": "every k-th in order"})
    args = ["--set", "eval_worlds=2", "--set", "eval_actions=4", "--set", "eval_checkpoints=[4]"]
    asked = [
        (str(other), args, "was trained holding out 'every k-th in order'"),
        (str(trained / "checkpoints" / "latest.pt"), [*args, "--set", "held_out_every=3"], "every 5-th setup"),
    ]
    for checkpoint, overrides, why in asked:
        assert main(["experimenter", "evaluate", checkpoint, *overrides]) == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith(f"physlearn experimenter: error: {checkpoint}: ") and why in err and "\n" not in err


def test_the_judge_plays_the_trained_experimenter_on_the_questions_it_asks(trained):
    # The two sides of the TrialPolicy seam: the judge's agent spec loads the checkpoint, and the judge's questions
    # reach a question-directed experimenter in its own vocabulary (a mismatch raised here once, at the first act).
    from physlearn.judge.judging import trial_question
    from physlearn.judge.play import play_trial
    from physlearn.judge.policies import AgentSpec, build_policy
    from physlearn.world.start_states import sample_starts

    policy = build_policy(AgentSpec("xp", "experimenter", str(trained / "checkpoints" / "latest.pt")), 0)
    rng = np.random.default_rng(1)
    setups, starts = draw_setups(rng, 2, every=5, held_out=True), sample_starts(rng, 2)
    questions = [trial_question(k, 0) for k in range(2)]
    frames = play_trial(policy, setups, starts, questions, 40)
    assert frames.shape == (2, 40, 22) and policy.name == "xp"
    assert policy.directed and policy._questions == ["force:" + questions[0]["pair"], "mass"]
