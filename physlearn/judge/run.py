"""The judgement run (``physlearn experiment judge``): every agent plays every held-out world for one trial per
seed, a learner and the ideal observer read the frames, and the report compares the agents with people.

Stages, each with its marker (:mod:`physlearn.experiments.stages`), so a re-run skips what is done and refuses, in
one line, a stage made by another config (``--overwrite`` starts again); a signal stops the job between stages:

* ``pretrain/catch``: a catch agent, only where an agent is ``kind: catch`` with no checkpoint (the comparison's
  catch stage, :func:`~physlearn.experiments.pretraining.pretrain_agent`, serial, at ``catch_actions``);
* ``units/<agent>/seed<s>/play``: the agent plays all worlds side by side, one trial each (``frames.npy``);
* ``units/<agent>/seed<s>/world<k>``: the learner and the ideal observer read that world's trial at each time,
  and its control periods are coded into Bramley et al.'s strategies.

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
from physlearn.experiments.config import CompareConfig, PretrainStageConfig
from physlearn.experiments.pretraining import held_out_worlds, pretrain_agent
from physlearn.experiments.stages import check_stop, mark_stage_done, stage_done
from physlearn.inference.factory import build_inference
from physlearn.inference.ideal import IdealObserverInference
from physlearn.judge.config import JudgeConfig, validate
from physlearn.judge.judging import read_trial, trial_question
from physlearn.judge.play import play_trial
from physlearn.judge.policies import AgentSpec, build_policy
from physlearn.judge.report import write_report
from physlearn.models.config import ModelConfig
from physlearn.models.factory import build_predictor
from physlearn.observer.strategies import code_trial
from physlearn.userfiles import read_bytes
from physlearn.world.setups import WorldSetup
from physlearn.world.start_states import sample_start

FRAMES_FILE = "frames.npy"
#: The fresh learner's loss weights over x, y, vx, vy: equal, as it has no training set to take them from.
UNIFORM_WEIGHTS = (0.25, 0.25, 0.25, 0.25)


def build_learner(config: JudgeConfig):
    """The learner's :class:`~physlearn.inference.base.WorldInference` over ``config.predictor`` (or a fresh
    conditioned relational model, seeded, whose free step has no weights)."""
    if config.predictor:
        loaded = load_predictor(config.predictor)
        model, weights = loaded.model, loaded.weights
    else:
        torch.manual_seed(0)
        model_config = ModelConfig(kind="relational")
        model_config.relational.conditioned = True
        model, weights = build_predictor(model_config), torch.tensor(UNIFORM_WEIGHTS)
    return build_inference(config.learner, model, weights)


def catch_checkpoint(config: JudgeConfig, progress: bool, stop: Any) -> str:
    """A catch agent pre-trained in the run directory (the comparison's catch stage, serial)."""
    compare = CompareConfig(
        name=config.name,
        run_dir=str(config.root),
        world_seed=config.world_seed,
        serial=True,
        pretrain=PretrainStageConfig(catch_actions=config.catch_actions, catch_minutes=config.catch_minutes),
    )
    compare.active.rqn.agent.hidden = config.catch_hidden
    return pretrain_agent(compare, progress, stop)


def world_start(config: JudgeConfig, world_index: int, seed: int):
    """The start state of a world's trial under ``seed``: one for every agent."""
    return sample_start(np.random.default_rng(np.random.SeedSequence([config.world_seed, seed, world_index])))


def _load_frames(path: Path) -> np.ndarray:
    return np.load(io.BytesIO(read_bytes(path, "trial frames")))


def play_stage(
    config: JudgeConfig, spec: AgentSpec, checkpoint: str, worlds: list, seed: int, directory: Path
) -> tuple[np.ndarray, dict[str, Any]]:
    """The agent's trials (W, T, 22) under ``seed`` (played, or read back), and the config they depend on."""
    identity = {
        "agent": dataclasses.asdict(spec),
        "checkpoint": checkpoint,
        "worlds": worlds,
        "world_seed": config.world_seed,
        "seed": seed,
        "trial_frames": config.trial_frames,
    }
    if stage_done(directory, identity) is None:
        setups = [WorldSetup.parse(w) for w in worlds]
        starts = [world_start(config, k, seed) for k in range(len(worlds))]
        questions = [trial_question(k, seed) for k in range(len(worlds))]
        policy = build_policy(spec, seed, f"agents.{spec.name}", checkpoint)
        frames = play_trial(policy, setups, starts, questions, config.trial_frames)
        directory.mkdir(parents=True, exist_ok=True)
        write_npy(directory / FRAMES_FILE, frames)
        mark_stage_done(directory, {"frames": FRAMES_FILE}, identity)
    return _load_frames(directory / FRAMES_FILE), identity


def read_stage(
    config: JudgeConfig,
    readers: dict,
    agent: str,
    played: dict,
    world_index: int,
    world: list,
    seed: int,
    frames: np.ndarray,
    directory: Path,
) -> dict[str, Any]:
    """One world's trial read by every reader and coded; its record (read back when done)."""
    identity = {
        "play": played,
        "predictor": config.predictor,
        "learner": dataclasses.asdict(config.learner),
        "ideal": dataclasses.asdict(config.ideal) if config.ideal_observer else None,
        "read_frames": config.read_frames(),
    }
    done = stage_done(directory, identity)
    if done is not None:
        return done["record"]
    truth, question = WorldSetup.parse(world), trial_question(world_index, seed)
    record = {
        "agent": agent,
        "world": world,
        "world_index": world_index,
        "seed": seed,
        "question": question,
        "readings": {
            name: read_trial(reader, frames, truth, question, config.read_frames()) for name, reader in readers.items()
        },
        "strategies": [period.code for period in code_trial(frames)],
    }
    mark_stage_done(directory, {"record": record}, identity)
    return record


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


def judge(config: JudgeConfig, progress: bool = True, stop: Any = None, log: Callable[[str], None] = print) -> Path:
    """Run (or resume) the judgement run; returns the path of report.md."""
    validate(config)
    torch.set_num_threads(config.threads)
    root = config.root
    root.mkdir(parents=True, exist_ok=True)
    save_config(config, root / "config.yaml")
    worlds = held_out_worlds(config.worlds, config.world_seed)
    readers = {"learner": build_learner(config)}
    if config.ideal_observer:
        readers["ideal"] = IdealObserverInference(config.ideal)
    checkpoints = {spec.name: spec.checkpoint for spec in config.agents}
    if any(spec.kind == "catch" and not spec.checkpoint for spec in config.agents):
        log("stage: catch pre-training (skipped when done)")
        trained = catch_checkpoint(config, progress, stop)
        checkpoints.update({s.name: trained for s in config.agents if s.kind == "catch" and not s.checkpoint})
    for k, spec in enumerate(config.agents):  # a bad checkpoint is refused before any trial is played
        build_policy(spec, 0, f"agents[{k}]", checkpoints[spec.name])
    units = []
    for spec in config.agents:
        for seed in range(config.seeds):
            check_stop(stop, f"agent {spec.name} seed {seed}")
            base = root / "units" / spec.name / f"seed{seed}"
            frames, played = play_stage(config, spec, checkpoints[spec.name], worlds, seed, base / "play")
            log(f"played: {spec.name} seed {seed}, {len(worlds)} worlds x {frames.shape[1]} frames")
            for k, world in enumerate(worlds):
                check_stop(stop, f"agent {spec.name} seed {seed} world {k}")
                record = read_stage(
                    config, readers, spec.name, played, k, world, seed, frames[k], base / f"world{k:02d}"
                )
                units.append(record)
                log(_progress_line(record))
    return write_report(config, worlds, units)
