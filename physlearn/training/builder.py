"""Builds the parts of an active-learning run from its config: the predictor learner, the RQN learner, the world's
test set and the rollout workers' spec (Acme's builder).

Each part has its own function, so another trainer (an agent trained across worlds, a new reward) can take the
parts it needs; :func:`build_active` makes them all for :class:`~physlearn.training.active.ActiveTrainer`. Building
reads the checkpoints and the world's test set (generating it once into its directory when it is not there) and
seeds torch's generator first, so the same config gives the same parts; it starts no Ray, no worker and no thread,
and changes no process setting beyond that seed: the trainer starts its workers when it trains.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from physlearn.agents.trainer import RQNTrainer
from physlearn.data.windows import WindowedSamples
from physlearn.devices import resolve_device
from physlearn.distributed.params import ParameterStore
from physlearn.distributed.workers import WorkerSpec
from physlearn.errors import InputError
from physlearn.methods import METHOD_SPECS, MethodSpec
from physlearn.models.factory import model_from_checkpoint
from physlearn.runs import load_checkpoint
from physlearn.training.active_config import ActiveConfig
from physlearn.training.intrinsic import IntrinsicConfig, OnlinePredictor
from physlearn.training.world_test_set import world_test_set
from physlearn.world.setups import WorldSetup


@dataclass
class WorldTestSet:
    """A world's held-out test windows, the fixed sample of them scored at each evaluation, and its free-flight part."""

    samples: WindowedSamples
    index: np.ndarray
    free_index: np.ndarray


@dataclass
class ActiveParts:
    """Everything an active-learning run is made of (:func:`build_active`)."""

    config: ActiveConfig
    #: The method's row of the table.
    method: MethodSpec
    #: The intrinsic reward, ``auto`` resolved to the method's own signal.
    intrinsic: IntrinsicConfig
    predictor: OnlinePredictor
    #: Where the RQN publishes its weights for the workers (versions; Ray object refs unless serial).
    store: ParameterStore
    #: The RQN learner; None where the method's player is not the agent.
    agent: RQNTrainer | None
    test_set: WorldTestSet
    #: What each rollout worker is (the loop adds each one's index and moves the seed on when a run resumes).
    worker: WorkerSpec


def method_intrinsic(config: ActiveConfig, method: MethodSpec) -> IntrinsicConfig:
    """The config's intrinsic reward with ``kind: auto`` resolved to the method's signal (a bad pairing refused)."""
    return dataclasses.replace(config.intrinsic, kind=method.resolve_signal(config.intrinsic.kind))


def build_predictor_learner(config: ActiveConfig) -> OnlinePredictor:
    """The pre-trained predictor of ``predictor.checkpoint``, learning online at the config's rate and batch."""
    if not config.predictor.checkpoint:
        raise InputError("predictor.checkpoint", "is required: a pre-trained predictor (physlearn predictor pretrain)")
    tensors, meta = load_checkpoint(config.predictor.checkpoint)
    model, weights = model_from_checkpoint(config.predictor.checkpoint, tensors, meta)
    return OnlinePredictor(
        model,
        weights,
        config.predictor.lr,
        config.predictor.batch_size,
        seed=config.seed,
        device=resolve_device(config.device),
    )


def build_rqn_learner(config: ActiveConfig, method: MethodSpec, store: ParameterStore) -> RQNTrainer | None:
    """The RQN trainer where the agent plays (from ``agent_checkpoint`` if given), publishing to ``store``."""
    if method.player != "agent":
        return None
    agent = RQNTrainer(config.rqn, config.seed, store.publish, config.device)
    if config.agent_checkpoint:
        agent.load_agent(config.agent_checkpoint)
    return agent


def world_test_directory(config: ActiveConfig, run_root: str | Path | None = None) -> Path:
    """Where the world's test set lives: ``test_dir``, else ``world_test`` in the run's directory."""
    return Path(config.test_dir or Path(run_root if run_root is not None else config.run_dir) / "world_test")


def build_test_set(config: ActiveConfig, directory: Path) -> WorldTestSet:
    """The world's held-out test set in ``directory`` (generated there once) and its scored sample."""
    return WorldTestSet(*world_test_set(config.setup, config.test_trials, config.test_samples, config.seed, directory))


def build_worker_spec(config: ActiveConfig, method: MethodSpec, intrinsic: IntrinsicConfig) -> WorkerSpec:
    """The rollout workers of the method: who plays, in which worlds, a trial per episode, staggered starts."""
    r = config.rollout
    return WorkerSpec(
        n_worlds=r.worlds_per_worker,
        seed=config.seed,
        hidden=config.rqn.agent.hidden,
        max_episode_actions=r.episode_actions,
        policy=method.policy,
        setup=list(config.setup) if method.worlds == "own" else None,
        end_on_catch=False,
        stagger_episodes=True,
        info_gain=intrinsic.info_gain_settings() if intrinsic.kind == "info_gain" else None,
    )


def build_active(config: ActiveConfig, run_root: str | Path | None = None) -> ActiveParts:
    """Every part of an active-learning run of ``config`` (module doc); ``run_root`` is the run's directory, where the
    test set goes unless ``test_dir`` says otherwise."""
    method = METHOD_SPECS[config.method]
    WorldSetup.parse(config.setup, "setup")
    intrinsic = method_intrinsic(config, method)
    torch.manual_seed(config.seed)  # the predictor's and the RQN's construction draw from it
    predictor = build_predictor_learner(config)
    store = ParameterStore(use_ray=not config.loop.serial)
    agent = build_rqn_learner(config, method, store)
    test_set = build_test_set(config, world_test_directory(config, run_root))
    worker = build_worker_spec(config, method, intrinsic)
    return ActiveParts(config, method, intrinsic, predictor, store, agent, test_set, worker)
