"""The judgement run (physlearn.judge): agents' policies, the readings of a trial, the paired tests with Holm's
correction, the ideal observer beside a learner, and the command's run directory and one-line errors."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import shutil

import numpy as np
import pytest
import torch
from _fixed_z import FixedZInference
from _judge_reader import read_with

from physlearn.agents.rqn import RQNetwork
from physlearn.cli.main import main
from physlearn.config import load_config, save_config
from physlearn.config_files import resolve_config_path
from physlearn.errors import InputError
from physlearn.evaluation.statistics import holm
from physlearn.experimenter import train as experimenter_train
from physlearn.experimenter.play import draw_setups
from physlearn.experiments.pretraining import held_out_worlds
from physlearn.experiments.stages import JobStopped, mark_stage_done
from physlearn.inference.base import WorldJudgement
from physlearn.inference.config import PERCEIVING_SIGMA
from physlearn.inference.ideal import IdealObserverInference
from physlearn.judge import pretraining as judge_pretraining
from physlearn.judge import run as judge_run
from physlearn.judge.comparisons import against_baselines, pairwise_tests
from physlearn.judge.config import JudgeConfig
from physlearn.judge.judging import read_trial, trial_question
from physlearn.judge.play import play_trial
from physlearn.judge.policies import AgentSpec, build_policy
from physlearn.judge.pretraining import experimenter_training, pretrain_jobs, training_identity
from physlearn.models.world_latent import setup_latent
from physlearn.observer.config import ObserverConfig
from physlearn.observer.hypotheses import full_space
from physlearn.runs import load_checkpoint, save_checkpoint
from physlearn.world.layout import HELD
from physlearn.world.setups import WorldSetup
from physlearn.world.start_states import sample_start

WORLDS = [WorldSetup.parse([0, 3, 0, 3, -3, 0, "B"]), WorldSetup.parse([-3, 0, 3, 0, 0, -3, "D"])]


def _starts(seed: int = 0):
    rng = np.random.default_rng(seed)
    return [sample_start(rng) for _ in WORLDS]


def test_the_policies_act_as_their_kinds_and_an_rqn_checkpoint_plays_its_network(tmp_path):
    torch.manual_seed(1)
    network = RQNetwork(8)
    path = save_checkpoint(tmp_path / "agent", {"network": network.state_dict()}, {"hidden": 8})
    frames = play_trial(build_policy(AgentSpec("p", "passive"), 0), WORLDS, _starts(), None, 60)
    assert frames.shape == (2, 60, 22)
    assert (frames[:, :, HELD] == 0).all()  # passive: nothing is ever held
    rqn = build_policy(AgentSpec("r", "rqn", str(path)), 0)
    obs = frames[:, -5:].astype(np.float32)
    with torch.no_grad():
        greedy = network(torch.from_numpy(obs)).argmax(dim=1).numpy()
    assert (rqn.act(obs) == greedy).all() and rqn.act(obs).dtype == np.int64
    a, b = (build_policy(AgentSpec("x", "random"), 3) for _ in range(2))
    a.reset(2, None), b.reset(2, None)
    assert [a.act(obs).tolist() for _ in range(5)] == [b.act(obs).tolist() for _ in range(5)]
    with pytest.raises(InputError, match="not an RQN checkpoint|no such checkpoint"):
        build_policy(AgentSpec("r", "rqn", str(tmp_path / "missing.pt")), 0)


def test_a_learner_that_gets_the_true_z_scores_one_on_every_question():
    frames = play_trial(build_policy(AgentSpec("r", "random"), 0), WORLDS, _starts(), None, 120)
    for k, truth in enumerate(WORLDS):
        for seed in (0, 1):
            knows = FixedZInference(setup_latent(truth))
            rows = read_trial(knows, frames[k], truth, trial_question(k, seed), [30, 120])
            assert [r["frame"] for r in rows] == [30, 120]
            assert all(r[s] == 1.0 for r in rows for s in ("force", "mass", "asked", "other"))
    wrong = read_trial(FixedZInference(setup_latent(WORLDS[1])), frames[0], WORLDS[0], {"kind": "mass"}, [120])[0]
    assert wrong["asked"] == 0.0 and wrong["force"] < 1.0  # another world's z is scored as wrong


def test_the_ideal_observer_judges_at_least_as_well_as_the_learner_on_the_same_frames():
    """Small sigma: the ideal observer's simulator is the world's, so at the end of the trial it knows at least what
    the default learner (the free step on free-motion segments, through perceptual noise) knows."""
    config = JudgeConfig()
    learner = judge_run.build_learner(config)
    ideal = IdealObserverInference(ObserverConfig(sigma=0.05))
    frames = play_trial(build_policy(AgentSpec("r", "random"), 2), WORLDS, _starts(5), None, 180)
    for k, truth in enumerate(WORLDS):
        question = trial_question(k, 0)
        mine = read_trial(learner, frames[k], truth, question, [180])[-1]
        best = read_trial(ideal, frames[k], truth, question, [180])[-1]
        assert best["force"] >= mine["force"] and best["mass"] >= mine["mass"]
        assert best["force"] == 1.0 and best["mass"] == 1.0


@pytest.mark.parametrize("name", [None, "judge", "judge_small"])
def test_the_judges_learner_is_the_perceiving_one_and_round_trips(name, tmp_path):
    path = name and resolve_config_path(name)
    config = load_config(JudgeConfig, path)
    assert (config.learner.method, config.learner.segments.sigma) == ("segments", PERCEIVING_SIGMA)
    if name:  # the packaged configs read at people's last time, 45 s
        assert config.read_frames() == [300, 600, 1200, 1800, 2700]
    if name == "judge":  # the default is the verdict: item 3's scale and every agent
        assert (config.worlds, config.seeds) == (20, 3)
        rewards = {s.reward for s in config.agents if s.kind == "experimenter" and s.trained_in_run}
        assert {"id_progress", "gamma_progress", "loss", "loss_drop"} <= rewards
        assert {s.kind for s in config.agents} >= {"passive", "random", "catch"}
        assert any(s.reward == "id_progress" and s.questions == "random" for s in config.agents)
    # the judge reads as config.perceivers perceivers; the experimenters' learner stays one
    assert judge_run.readers_for(config, False)["learner"].config.perceivers == config.perceivers
    assert experimenter_training(config, config.agents[0], [], tmp_path).learner.segments.perceivers == 1
    save_config(config, tmp_path / "config.yaml")
    assert load_config(JudgeConfig, tmp_path / "config.yaml") == config
    assert load_config(JudgeConfig, path, ["learner.segments.sigma=0.05"]).learner.segments.sigma == 0.05


def _units(values: dict[str, list[float]]) -> list[dict]:
    """One unit per agent and world, the learner's force, mass and asked accuracy at frame 60 as given (and the asked
    log score one less); the worlds are asked force and mass questions by turns."""
    return [
        {
            "agent": agent,
            "world": [k, 0, 0, 0, 0, 0, "same"],
            "question": {"kind": ("force", "mass")[k % 2]},
            "readings": {"learner": [{"frame": 60, "force": v, "mass": v, "asked": v, "asked_log_p": v - 1}]},
        }
        for agent, per_world in values.items()
        for k, v in enumerate(per_world)
    ]


def test_the_sign_tests_between_agents_are_holm_corrected_as_one_family():
    units = _units({"a": [0.9] * 6, "b": [0.5] * 6, "c": [0.5, 0.6, 0.4, 0.5, 0.6, 0.4]})
    result = pairwise_tests(units, ["a", "b", "c"], [60])
    tests = result["tests"]
    assert result["holm"]["family"] == len(tests) == 18  # 3 pairs x 6 measures, the learner alone
    asked = next(t for t in tests if (t["agent_a"], t["agent_b"], t["measure"]) == ("a", "b", "force_asked"))
    assert asked["n"] == 3  # the force trials' worlds only
    a_b = next(t for t in tests if (t["agent_a"], t["agent_b"], t["measure"]) == ("a", "b", "force"))
    assert (a_b["higher"], a_b["lower"], a_b["sign_p"]) == (6, 0, 2 / 64)
    log_p = next(t for t in tests if (t["agent_a"], t["agent_b"], t["measure"]) == ("a", "b", "mass_asked_log_p"))
    assert (log_p["n"], log_p["higher"], round(log_p["difference"]["mean"], 6)) == (3, 3, 0.4)
    assert a_b["sign_p"] < 0.05 < a_b["holm_p"]  # significant alone, not after the family's correction
    assert [t["holm_p"] for t in tests] == holm([t["sign_p"] for t in tests])
    b_c = next(t for t in tests if (t["agent_a"], t["agent_b"]) == ("b", "c"))
    assert (b_c["higher"], b_c["ties"], b_c["lower"]) == (2, 2, 2)


def test_the_verdicts_family_orients_each_experimenter_against_the_baselines():
    units = _units({"rand": [0.5] * 10, "x": [0.9] * 10, "y": [0.4] * 10})
    tests = pairwise_tests(units, ["rand", "x", "y"], [60])  # rand is agent a in both of its pairs
    verdict = against_baselines(tests, ["x", "y"], ["rand"], 60)
    assert verdict["holm"]["family"] == 12  # 2 experimenters x 1 baseline x 6 measures
    x, y = (next(t for t in verdict["tests"] if (t["agent"], t["measure"]) == (a, "force")) for a in "xy")
    assert (round(x["difference"], 6), x["higher"], x["lower"], x["beats"]) == (0.4, 10, 0, True)
    assert x["holm_p"] == 12 * 2 / 2**10 < x["holm_p_all"]  # its own family of 12, not the run's 18
    assert (round(y["difference"], 6), y["higher"], y["lower"], y["beats"]) == (-0.1, 0, 10, False)


def _tiny(tmp_path, *extra: str) -> JudgeConfig:
    return load_config(
        JudgeConfig,
        None,
        [
            f"run_dir={tmp_path / 'run'}",
            "worlds=2",
            "seeds=2",
            "trial_frames=120",
            "times=[0.5, 1, 2, 45]",
            "agents=[{name: still, kind: passive}, {name: rand, kind: random}]",
            "ideal_observer=false",
            "parallel=1",
            *extra,
        ],
    )


def test_a_run_with_a_true_z_learner_reports_one_resumes_and_refuses_another_config(tmp_path, monkeypatch):
    class ByWorld:
        """The true-z reader of whichever world the run is reading (the run resets it per trial)."""

        def reset(self):
            self.inner = None

        def observe(self, frames):
            pass

        def judgement(self):
            return WorldJudgement.from_latent(setup_latent(self.truth))

        def uncertainty(self):
            return 0.0

    read_with(monkeypatch, ByWorld())
    lines: list[str] = []
    report = judge_run.judge(_tiny(tmp_path), progress=False, log=lines.append)
    summary = json.loads((report.parent / "summary.json").read_text())
    assert summary["frames"] == [30, 60, 120]  # 45 s lies past a 120-frame trial
    for agent in ("still", "rand"):
        force = summary["accuracy"][agent]["learner"]["force"]
        assert {f: s["mean"] for f, s in force.items()} == {"30": 1.0, "60": 1.0, "120": 1.0}
        # a point estimate that is right is sure of the truth: log score 0 on the asked question
        assert all(s["mean"] == 0.0 for s in summary["accuracy"][agent]["learner"]["force_asked_log_p"].values())
    assert all(t["sign_p"] == 1.0 and t["ties"] == 2 for t in summary["pairwise"]["tests"])
    text = report.read_text()
    assert "judgements.png" in text and "45 s" in text and (report.parent / "judgements.png").stat().st_size > 0
    assert "force asked, log p" in text and "| the uniform prior |  |  | -1.10 | -1.61 |  |" in text
    assert sum(line.startswith("played:") for line in lines) == 4

    def no_play(*args, **kwargs):
        raise AssertionError("a finished stage was played again")

    monkeypatch.setattr(judge_run, "play_trial", no_play)
    again = judge_run.judge(_tiny(tmp_path), progress=False, log=lambda line: None)
    assert json.loads((again.parent / "summary.json").read_text())["accuracy"] == summary["accuracy"]
    with pytest.raises(InputError, match="another config: learner.gradient.lr"):
        judge_run.judge(_tiny(tmp_path, "learner.gradient.lr=0.2"), progress=False, log=lambda line: None)
    # the reading's perceivers are the read stage's: another count re-reads, refused here without --overwrite
    with pytest.raises(InputError, match="another config: perceivers"):
        judge_run.judge(_tiny(tmp_path, "perceivers=2"), progress=False, log=lambda line: None)
    # a reading made before a score was added lacks it: refused, not reported with a gap
    monkeypatch.setattr(judge_run, "SCORES", ("force", "mass", "asked", "other"))
    with pytest.raises(InputError, match="another config: scores"):
        judge_run.judge(_tiny(tmp_path), progress=False, log=lambda line: None)
    monkeypatch.undo()
    read_with(monkeypatch, ByWorld())
    # a reading made by older reading code (no config key tells) is refused too
    monkeypatch.setattr(judge_run, "READING_VERSION", judge_run.READING_VERSION + 1)
    with pytest.raises(InputError, match="another config: reading_version"):
        judge_run.judge(_tiny(tmp_path), progress=False, log=lambda line: None)


@pytest.mark.parametrize(
    "override, where",
    [
        ("agents=[{name: x, kind: rqn}]", "agents[0].checkpoint: kind rqn needs a checkpoint"),
        ("agents=[{name: x, kind: magic}]", "agents[0].kind"),
        ("agents=[{name: x, kind: passive}, {name: x, kind: random}]", "agents[1].name: 'x' is named twice"),
        ("times=[30, 10]", "times: must be positive seconds in increasing order"),
        ("agents=[{name: x, kind: experimenter, reward: magic}]", "agents[0].reward: 'magic': choose from"),
        ("agents=[{name: x, kind: experimenter, reward: loss, questions: random}]", "agents[0].questions"),
        ("agents=[{name: x, kind: random, reward: id_progress}]", "agents[0].reward: reward, reward_scale and"),
        ("agents=[{name: x, kind: experimenter, question_frame: odd}]", "agents[0].question_frame: 'odd' is not"),
        ("agents=[{name: x, kind: passive, question_frame: canonical}]", "agents[0].reward: reward, reward_scale"),
        ("times=[0.001, 0.002]", "times: fall on frames [0, 0]"),
    ],
)
def test_a_bad_agent_spec_or_time_is_one_line_and_exit_2(tmp_path, capsys, override, where):
    run_dir = tmp_path / "run"
    assert main(["experiment", "judge", "--set", f"run_dir={run_dir}", "--set", override]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and where in err and "Traceback" not in err
    assert not run_dir.exists()


def test_a_missing_rqn_checkpoint_is_refused_before_any_trial(tmp_path, capsys):
    run_dir = tmp_path / "run"
    spec = f"agents=[{{name: x, kind: rqn, checkpoint: {tmp_path / 'none.pt'}}}]"
    assert main(["experiment", "judge", "--set", f"run_dir={run_dir}", "--set", spec]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "agents[0].checkpoint" in err and "no such checkpoint" in err
    assert not (run_dir / "units").exists()


def test_a_stop_ends_the_job_between_stages_and_keeps_what_was_done(tmp_path):
    class StopAfterFirstPlay:
        """A stop flag that turns true once the first agent's trials are played."""

        def __init__(self):
            self.lines: list[str] = []

        def __bool__(self):
            return any(line.startswith("played:") for line in self.lines)

    stop = StopAfterFirstPlay()
    config = _tiny(tmp_path)
    with pytest.raises(JobStopped):
        judge_run.judge(config, progress=False, stop=stop, log=stop.lines.append)
    units = config.root / "units"
    assert (units / "still" / "seed0" / "play" / "done.json").exists()
    assert not (units / "still" / "seed0" / "world00").exists() and not (config.root / "report.md").exists()


def _with_experimenter(tmp_path, *extra: str) -> JudgeConfig:
    """The tiny run with an identification-progress experimenter trained in it, briefly, against a learner whose
    noise is not the default's."""
    return _tiny(
        tmp_path,
        "agents=[{name: still, kind: passive}, {name: xp, kind: experimenter, reward: id_progress}]",
        "seeds=1",
        "learner.segments.sigma=0.25",
        "experimenter.episodes=2",
        "experimenter.worlds=2",
        "experimenter.episode_actions=4",
        *extra,
    )


def test_an_experimenter_with_no_checkpoint_is_trained_with_the_judges_learner_then_reused(tmp_path, capsys):
    config = _with_experimenter(tmp_path)
    judge_run.judge(config, progress=False, log=lambda line: None)
    stage = config.root / "pretrain" / "xp"
    done = json.loads((stage / "done.json").read_text())
    _, meta = load_checkpoint(stage / "checkpoints" / "latest.pt")
    trained = meta["config"]
    assert trained["learner"]["method"] == "segments" and trained["learner"]["segments"]["sigma"] == 0.25
    assert trained["reward"]["kind"] == "id_progress" and trained["episodes"] == done["episodes"] == 2
    held_out = json.loads((config.root / "summary.json").read_text())["worlds"]
    assert trained["exclude_setups"] == held_out
    play = json.loads((config.root / "units" / "xp" / "seed0" / "play" / "done.json").read_text())
    assert play["config"]["checkpoint"] == str(stage / "checkpoints" / "latest.pt")
    made = (stage / "done.json").stat().st_mtime_ns
    judge_run.judge(_with_experimenter(tmp_path), progress=False, log=lambda line: None)
    assert (stage / "done.json").stat().st_mtime_ns == made  # reused, not trained again
    code = main(
        ["experiment", "judge", "--config", str(config.root / "config.yaml"), "--set", "experimenter.episodes=3"]
    )
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and "another config: episodes" in err and str(stage) in err


def test_a_retrained_experimenter_is_played_and_read_again_and_the_others_are_reused(tmp_path):
    judge_run.judge(_with_experimenter(tmp_path), progress=False, log=lambda line: None)
    config = _with_experimenter(tmp_path, "experimenter.episodes=3")
    shutil.rmtree(config.root / "pretrain" / "xp")  # its training stage removed: this run retrains it, longer
    lines: list[str] = []
    judge_run.judge(config, progress=False, log=lines.append)
    assert [line.split(",")[0] for line in lines if line.startswith(("pre-trained:", "played:"))] == [
        "pre-trained: xp (experimenter)",
        "played: xp seed 0",
    ]
    read = [line.split(":")[0] for line in lines if " world " in line]
    assert read == ["xp seed 0 world 0", "xp seed 0 world 1"]  # its reads redone, the passive agent's reused
    play = json.loads((config.root / "units" / "xp" / "seed0" / "play" / "done.json").read_text())
    checkpoint = config.root / "pretrain" / "xp" / "checkpoints" / "latest"
    held = checkpoint.with_suffix(".pt").read_bytes() + checkpoint.with_suffix(".json").read_bytes()
    assert play["config"][judge_run.CHECKPOINT_DIGEST] == hashlib.sha256(held).hexdigest()


def test_a_checkpoints_bytes_are_a_play_stages_input_redone_when_changed_and_none_without_one(tmp_path):
    config, worlds = _tiny(tmp_path), [[0, 3, 0, 3, -3, 0, "B"]]
    passive = judge_run.play_identity(config, AgentSpec("p", "passive"), "", worlds, 0)
    assert judge_run.CHECKPOINT_DIGEST not in passive  # as before: its old plays are reused
    torch.manual_seed(1)
    path = save_checkpoint(tmp_path / "agent", {"network": RQNetwork(8).state_dict()}, {"hidden": 8})
    spec = AgentSpec("r", "rqn", str(path))
    made = judge_run.play_identity(config, spec, str(path), worlds, 0)
    stage = tmp_path / "play"
    mark_stage_done(stage, {}, made)
    assert judge_run.stage_done(stage, made, judge_run.PLAY_INPUTS) is not None
    save_checkpoint(tmp_path / "agent", {"network": RQNetwork(8).state_dict()}, {"hidden": 8})  # other weights
    asked = judge_run.play_identity(config, spec, str(path), worlds, 0)
    assert asked != made and judge_run.stage_done(stage, asked, judge_run.PLAY_INPUTS) is None  # played again
    with pytest.raises(InputError, match="another config: checkpoint_sha256 .*, seed"):  # not its input only
        judge_run.stage_done(stage, {**asked, "seed": 1}, judge_run.PLAY_INPUTS)
    old = {k: v for k, v in made.items() if k != judge_run.CHECKPOINT_DIGEST}
    mark_stage_done(stage, {}, old)  # a play marked before the digest was recorded: refused, not redone
    with pytest.raises(InputError, match="another config: checkpoint_sha256"):
        judge_run.stage_done(stage, asked, judge_run.PLAY_INPUTS)


@pytest.mark.parametrize("constant, key", [("HELD_OUT_RULE", "held_out_rule"), ("READING_VERSION", "reading_version")])
def test_an_experimenter_trained_under_another_held_out_rule_or_reading_code_is_refused(
    tmp_path, monkeypatch, constant, key
):
    config = _with_experimenter(tmp_path)
    worlds = held_out_worlds(config.worlds, config.world_seed)
    training = experimenter_training(config, config.agents[1], worlds, config.root.resolve())
    mark_stage_done(training.run_dir, {}, training_identity(training))
    assert pretrain_jobs(config, worlds)[1][0].name == "xp"  # matches (no checkpoint yet: trained again)
    monkeypatch.setattr(judge_pretraining, constant, f"{getattr(judge_pretraining, constant)}, changed")
    with pytest.raises(InputError, match=f"another config: {key}"):
        pretrain_jobs(config, worlds)


def test_an_agents_question_frame_or_else_the_sections_is_what_its_stage_trains_in(tmp_path):
    config = _with_experimenter(tmp_path, "experimenter.question_frame=canonical")
    assert experimenter_training(config, config.agents[1], [], tmp_path).question_frame == "canonical"
    spec = dataclasses.replace(config.agents[1], question_frame="none")
    training = experimenter_training(config, spec, [], tmp_path)
    assert training.question_frame == "none" and training_identity(training)["question_frame"] == "none"


def test_the_training_worlds_of_an_experimenter_exclude_the_judges_held_out_worlds(monkeypatch):
    config = load_config(JudgeConfig, resolve_config_path("judge"))
    worlds = held_out_worlds(config.worlds, config.world_seed)
    spec = next(s for s in config.agents if s.kind == "experimenter")
    training = experimenter_training(config, spec, worlds, config.root)
    assert training.exclude_setups == worlds and training.learner.segments == config.learner.segments
    judged = {WorldSetup.parse(w) for w in worlds}
    drawn: list = []

    def spy(rng, n, every, held_out, exclude=()):
        assert set(exclude) == judged and not held_out
        drawn.extend(draw_setups(rng, n, every, held_out, exclude))
        return drawn[-n:]

    monkeypatch.setattr(experimenter_train, "draw_setups", spy)
    trainer = experimenter_train.ExperimenterTrainer(dataclasses.replace(training, worlds=2, episode_actions=1), None)
    trainer.play_round()
    assert len(drawn) == 2
    # The draw itself: left only 300 setups besides the judge's worlds, it finds those and never a judged one.
    space = full_space().setups  # is_held_out's order
    allowed = [s for k, s in enumerate(space) if k % training.held_out_every and s not in judged][:300]
    others = set(space) - set(allowed)
    picked = draw_setups(np.random.default_rng(0), 30, training.held_out_every, False, exclude=others | judged)
    assert set(picked) <= set(allowed)


def test_the_parallel_and_the_serial_run_give_the_same_records(tmp_path, ray_session):
    records = {}
    for parallel in (1, 2):
        config = _tiny(
            tmp_path / str(parallel),
            *("seeds=1", "trial_frames=60", "times=[0.5, 1]", "ideal_observer=true", "ideal_worlds=1"),
            f"parallel={parallel}",
        )
        report = judge_run.judge(config, progress=False, log=lambda line: None)
        records[parallel] = json.loads((report.parent / "summary.json").read_text())["units"]
    assert records[1] == records[2] and len(records[1]) == 2 * 2
    assert all(("ideal" in r["readings"]) == (r["world_index"] == 0) for r in records[1])
