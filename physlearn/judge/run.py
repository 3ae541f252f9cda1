"""The judgement run (``physlearn experiment judge``): every agent plays every held-out world for one trial per
seed, a learner and the ideal observer read the frames, and the report compares the agents with people.

Stages, each with its marker (:mod:`physlearn.experiments.stages`), so a re-run skips what is done and refuses, in
one line, a stage made by another config or reading code (``--overwrite`` starts again), and plays (and reads)
again an agent whose checkpoint's bytes changed (:func:`play_identity`); a signal stops the job between stages:

* ``pretrain/catch``, ``pretrain/<agent>``: the agents the run trains itself, a catch agent and the experimenters
  with no checkpoint (:mod:`physlearn.judge.pretraining`; the experimenters against the judge's own learner);
* ``units/<agent>/seed<s>/play``: the agent plays all worlds side by side, one trial each (``frames.npy``);
* ``units/<agent>/seed<s>/world<k>``: the learner (as ``perceivers`` perceivers) and the ideal observer (on the first
  ``ideal_worlds``) read that world's trial at each time, and its control periods are coded into Bramley et al.'s
  strategies.

Each kind of stage runs after the one before, its stages independent of each other: ``parallel`` of them at once as
Ray tasks, or one by one in this process (:mod:`physlearn.judge.tasks`). The driver checks the markers of every
stage of a kind before it runs any of them, and files (writes, marks) each play and read as its result comes back.

Every agent meets the same worlds (:func:`~physlearn.experiments.pretraining.held_out_worlds`, the comparison's) from
the same start states (one per world and seed) and is asked the same question there
(:func:`~physlearn.judge.judging.trial_question`).
"""

from __future__ import annotations

import dataclasses
import io
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import torch

from physlearn.atomic import write_npy
from physlearn.config import save_config
from physlearn.evaluation.predictor_table import load_predictor
from physlearn.experiments.pretraining import held_out_worlds
from physlearn.experiments.stages import mark_stage_done, stage_done
from physlearn.inference.factory import READING_VERSION, build_inference
from physlearn.inference.ideal import IdealObserverInference
from physlearn.judge.config import JudgeConfig, validate
from physlearn.judge.judging import SCORES, read_trial, trial_question
from physlearn.judge.play import play_trial
from physlearn.judge.policies import AgentSpec, build_policy
from physlearn.judge.pretraining import pretrain_jobs, run_pretrain_job
from physlearn.judge.report import write_report
from physlearn.judge.tasks import map_stage
from physlearn.models.config import ModelConfig
from physlearn.models.factory import build_predictor
from physlearn.observer.strategies import code_trial
from physlearn.runs.checkpoints import checkpoint_sha256
from physlearn.userfiles import read_bytes
from physlearn.world.setups import WorldSetup
from physlearn.world.start_states import sample_start

FRAMES_FILE = "frames.npy"
#: A play identity's key for the digest of the agent's checkpoint (:func:`play_identity`).
CHECKPOINT_DIGEST = "checkpoint_sha256"
#: The keys of a play and of a read stage's identity that record an input, not a config: a stage that differs in
#: these only is redone (its agent's checkpoint was made again), not refused.
PLAY_INPUTS = (CHECKPOINT_DIGEST,)
READ_INPUTS = tuple(f"play.{key}" for key in PLAY_INPUTS)
#: The fresh learner's loss weights over x, y, vx, vy: equal, as it has no training set to take them from.
UNIFORM_WEIGHTS = (0.25, 0.25, 0.25, 0.25)


def build_learner(config: JudgeConfig, perceivers: int | None = None):
    """The learner's :class:`~physlearn.inference.base.WorldInference` over ``config.predictor`` (or a fresh
    conditioned relational model, seeded, whose free step has no weights); the perceiving learner with
    ``perceivers`` perceivers where given (the judge's reading: ``config.perceivers``), else its config's."""
    if config.predictor:
        loaded = load_predictor(config.predictor)
        model, weights = loaded.model, loaded.weights
    else:
        torch.manual_seed(0)
        model_config = ModelConfig(kind="relational")
        model_config.relational.conditioned = True
        model, weights = build_predictor(model_config), torch.tensor(UNIFORM_WEIGHTS)
    learner = config.learner
    if perceivers is not None:
        learner = dataclasses.replace(learner, segments=dataclasses.replace(learner.segments, perceivers=perceivers))
    return build_inference(learner, model, weights)


def world_start(config: JudgeConfig, world_index: int, seed: int):
    """The start state of a world's trial under ``seed``: one for every agent."""
    return sample_start(np.random.default_rng(np.random.SeedSequence([config.world_seed, seed, world_index])))


def _load_frames(path: Path) -> np.ndarray:
    return np.load(io.BytesIO(read_bytes(path, "trial frames")))


@dataclasses.dataclass
class PlayTask:
    """One play stage: ``spec`` plays every world for one trial under ``seed``."""

    config: JudgeConfig
    spec: AgentSpec
    checkpoint: str
    worlds: list
    seed: int
    identity: dict[str, Any]
    directory: Path


def play_identity(config: JudgeConfig, spec: AgentSpec, checkpoint: str, worlds: list, seed: int) -> dict[str, Any]:
    """What a play stage depends on: the agent, its checkpoint's path and what the file holds, the worlds, starts
    and length.

    What the checkpoint holds is the sha256 of its two files (:func:`~physlearn.runs.checkpoints.checkpoint_sha256`,
    :data:`CHECKPOINT_DIGEST`), for every agent with one: one rule for an agent trained in the run (retrained at the
    same path when its training stage was redone) and for a file given, which may be replaced outside the run. The
    training stage's identity would miss both a file replaced and a stage retrained to another end under the same
    config (cut by its time cap). The files are small (the default experimenter's .pt is 61 kB, hashed with its
    manifest in 0.1 ms): a run's plays add milliseconds. The digest is an input, not a config: a play that differs
    in it only is played again, not refused (:func:`stage_done`'s ``inputs``). An agent with no checkpoint
    (passive, random, scripted) records none, so its identity is as before."""
    identity = {
        "agent": dataclasses.asdict(spec),
        "checkpoint": checkpoint,
        "worlds": worlds,
        "world_seed": config.world_seed,
        "seed": seed,
        "trial_frames": config.trial_frames,
    }
    if checkpoint:
        identity[CHECKPOINT_DIGEST] = checkpoint_sha256(checkpoint)
    return identity


def play(task: PlayTask) -> np.ndarray:
    """The agent's trials (W, T, 22) under the task's seed."""
    torch.set_num_threads(task.config.threads)
    setups = [WorldSetup.parse(w) for w in task.worlds]
    starts = [world_start(task.config, k, task.seed) for k in range(len(task.worlds))]
    questions = [trial_question(k, task.seed) for k in range(len(task.worlds))]
    policy = build_policy(task.spec, task.seed, f"agents.{task.spec.name}", task.checkpoint)
    return play_trial(policy, setups, starts, questions, task.config.trial_frames)


@dataclasses.dataclass
class ReadTask:
    """One read stage: one world's trial under one seed, read by the learner (and the ideal observer)."""

    config: JudgeConfig
    agent: str
    world_index: int
    world: list
    seed: int
    frames: np.ndarray
    identity: dict[str, Any]
    directory: Path


def read_identity(config: JudgeConfig, played: dict[str, Any], world_index: int) -> dict[str, Any]:
    """What a read stage depends on: its play, its readers, the version of the learner's reading code
    (:data:`~physlearn.inference.factory.READING_VERSION`), and the scores a reading holds (a record read before a
    score was added lacks it, so it is refused rather than reported with a gap)."""
    return {
        "play": played,
        "scores": list(SCORES),
        "reading_version": READING_VERSION,
        "predictor": config.predictor,
        "learner": dataclasses.asdict(config.learner),
        "perceivers": config.perceivers,
        "ideal": dataclasses.asdict(config.ideal) if config.reads_ideal(world_index) else None,
        "read_frames": config.read_frames(),
    }


#: Readers built in this process, by the config that names them (a Ray worker builds them once for many trials).
_READERS: dict[str, dict[str, Any]] = {}


def readers_for(config: JudgeConfig, with_ideal: bool) -> dict[str, Any]:
    """The learner (and the ideal observer) ``config`` names, built once per process."""
    key = repr((config.predictor, config.learner, config.perceivers, config.ideal if with_ideal else None))
    if key not in _READERS:
        readers = {"learner": build_learner(config, config.perceivers)}
        if with_ideal:
            readers["ideal"] = IdealObserverInference(config.ideal)
        _READERS[key] = readers
    return _READERS[key]


def read(task: ReadTask) -> dict[str, Any]:
    """One world's trial read by every reader at each time and coded: its record."""
    config = task.config
    torch.set_num_threads(config.threads)
    readers = readers_for(config, config.reads_ideal(task.world_index))
    truth, question = WorldSetup.parse(task.world), trial_question(task.world_index, task.seed)
    return {
        "agent": task.agent,
        "world": task.world,
        "world_index": task.world_index,
        "seed": task.seed,
        "question": question,
        "readings": {
            name: read_trial(reader, task.frames, truth, question, config.read_frames())
            for name, reader in readers.items()
        },
        "strategies": [period.code for period in code_trial(task.frames)],
    }


def _progress_line(record: dict[str, Any]) -> str:
    parts = []
    for name, rows in record["readings"].items():
        last = rows[-1]
        parts.append(f"{name} force {last['force']:.2f} mass {last['mass']:.0f}")
    when = record["readings"]["learner"][-1]["seconds"]
    return (
        f"{record['agent']} seed {record['seed']} world {record['world_index']}: at {when:g} s "
        + ", ".join(parts)
        + f"; {len(record['strategies'])} control periods"
    )


def pretrain(config: JudgeConfig, worlds: list, stop: Any, log: Callable[[str], None]) -> dict[str, str]:
    """Every agent's checkpoint: given, or trained in the run (the pending stages ``parallel`` at once)."""
    checkpoints = {spec.name: spec.checkpoint for spec in config.agents}
    trained, jobs = pretrain_jobs(config, worlds)
    checkpoints.update(trained)
    if jobs:
        log("stage: pre-training " + ", ".join(f"{j.name} ({j.kind})" for j in jobs))
    by_name = {job.name: job for job in jobs}
    if config.parallel <= 1:
        results = map_stage(lambda job: run_pretrain_job(job, stop), jobs, 1, stop, lambda j: f"pre-training {j.name}")
    else:
        results = map_stage(run_pretrain_job, jobs, config.parallel, stop, lambda j: f"pre-training {j.name}")
    for result in results:
        job = by_name[result["name"]]
        checkpoints[job.name] = job.checkpoint
        actions, seconds = result.get("actions", 0), result.get("seconds", 0.0)
        log(f"pre-trained: {job.name} ({job.kind}), {actions:,} actions in {seconds:.0f} s")
    return checkpoints


def play_all(config: JudgeConfig, checkpoints: dict[str, str], worlds: list, stop: Any, log) -> dict:
    """Every (agent, seed)'s trials and its play stage's identity: read back, or played (``parallel`` at once)."""
    plays: dict[tuple[str, int], tuple[np.ndarray, dict]] = {}
    pending = []
    for spec in config.agents:
        for seed in range(config.seeds):
            directory = config.root / "units" / spec.name / f"seed{seed}" / "play"
            identity = play_identity(config, spec, checkpoints[spec.name], worlds, seed)
            if stage_done(directory, identity, PLAY_INPUTS) is None:
                pending.append(PlayTask(config, spec, checkpoints[spec.name], worlds, seed, identity, directory))
            else:
                plays[spec.name, seed] = (_load_frames(directory / FRAMES_FILE), identity)
    tasks = {(t.spec.name, t.seed): t for t in pending}

    def played(task: PlayTask) -> tuple[str, int, np.ndarray]:
        return task.spec.name, task.seed, play(task)

    for name, seed, frames in map_stage(
        played, pending, config.parallel, stop, lambda t: f"agent {t.spec.name} seed {t.seed}"
    ):
        task = tasks[name, seed]
        task.directory.mkdir(parents=True, exist_ok=True)
        write_npy(task.directory / FRAMES_FILE, frames)
        mark_stage_done(task.directory, {"frames": FRAMES_FILE}, task.identity)
        plays[name, seed] = (frames, task.identity)
        log(f"played: {name} seed {seed}, {len(worlds)} worlds x {frames.shape[1]} frames")
    return plays


def read_all(config: JudgeConfig, plays: dict, worlds: list, stop: Any, log) -> list[dict[str, Any]]:
    """Every trial's record, in agent, seed, world order: read back, or read (``parallel`` at once, the ideal
    observer's first: they are the long ones; then world by world)."""
    records: dict[tuple[str, int, int], dict[str, Any]] = {}
    pending = []
    for spec in config.agents:
        for seed in range(config.seeds):
            frames, played = plays[spec.name, seed]
            for k, world in enumerate(worlds):
                directory = config.root / "units" / spec.name / f"seed{seed}" / f"world{k:02d}"
                identity = read_identity(config, played, k)
                done = stage_done(directory, identity, READ_INPUTS)
                if done is None:
                    pending.append(ReadTask(config, spec.name, k, world, seed, frames[k], identity, directory))
                else:
                    records[spec.name, seed, k] = done["record"]
    # The long ones (the ideal observer's) first, then world by world: a run stopped midway has every agent read on
    # the same worlds (stable: agents in the config's order within a world and seed).
    pending.sort(key=lambda t: (not config.reads_ideal(t.world_index), t.world_index, t.seed))
    tasks = {(t.agent, t.seed, t.world_index): t for t in pending}
    for record in map_stage(
        read, pending, config.parallel, stop, lambda t: f"agent {t.agent} seed {t.seed} world {t.world_index}"
    ):
        key = (record["agent"], record["seed"], record["world_index"])
        mark_stage_done(tasks[key].directory, {"record": record}, tasks[key].identity)
        records[key] = record
        log(_progress_line(record))
    return [records[s.name, seed, k] for s in config.agents for seed in range(config.seeds) for k in range(len(worlds))]


def judge(config: JudgeConfig, progress: bool = True, stop: Any = None, log: Callable[[str], None] = print) -> Path:
    """Run (or resume) the judgement run; returns the path of report.md."""
    validate(config)
    torch.set_num_threads(config.threads)
    root = config.root
    root.mkdir(parents=True, exist_ok=True)
    save_config(config, root / "config.yaml")
    worlds = held_out_worlds(config.worlds, config.world_seed)
    checkpoints = pretrain(config, worlds, stop, log)
    for k, spec in enumerate(config.agents):  # a bad checkpoint is refused before any trial is played
        build_policy(spec, 0, f"agents[{k}]", checkpoints[spec.name])
    plays = play_all(config, checkpoints, worlds, stop, log)
    units = read_all(config, plays, worlds, stop, log)
    return write_report(config, worlds, units)
