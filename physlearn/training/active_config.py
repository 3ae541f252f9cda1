"""The config of active learning in one new world (:mod:`physlearn.training.active`).

:class:`ActiveConfig` is composed of its parts' own configs, each with the defaults of active learning set where it
is composed: ``loop`` (:class:`~physlearn.training.loop.LoopConfig`, what the actor-learner loop reads), ``rqn``
(:class:`~physlearn.agents.config.RQNTrainingConfig`, what the RQN trainer reads), ``rollout`` (the worker pool),
``predictor``, ``intrinsic`` and the others. The run's own keys (``seed``, ``run_dir``, ``device``, ``threads``,
the method, world and budget) stay at the top.

Before this composition the loop's and the RQN's keys were top-level keys (``seed`` and ``run_dir`` still are):
:data:`MOVED_KEYS` maps each to its section, so configs, saved ``config.yaml`` files and ``--set`` written with the
old keys load to the same values (:func:`physlearn.config.upgrade_keys`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from physlearn.agents.config import AgentConfig, EpsilonConfig, RQNTrainingConfig
from physlearn.config import BUDGET_MAX_FRAMES, option
from physlearn.devices import device_option, threads_option
from physlearn.distributed.runner import WorkerPoolConfig
from physlearn.methods import METHODS
from physlearn.training.intrinsic import IntrinsicConfig
from physlearn.training.knowledge import KnowledgeConfig
from physlearn.training.loop import LoopConfig
from physlearn.training.world_identification import IdentificationConfig
from physlearn.world.constants import FRAMES_PER_ACTION, OPENING_FRAMES, TRIAL_FRAMES


@dataclass
class OnlinePredictorConfig:
    checkpoint: str = option("", "pre-trained predictor checkpoint (`physlearn predictor pretrain`); required")
    lr: float = option(1e-4, "Adam learning rate of the predictor in the new world", min=0.0, max=1.0)
    batch_size: int = option(1024, "predictor minibatch (the dissertation trained with batch 1)", min=1, max=1 << 20)


@dataclass
class SeparateConfig:
    agent_actions_per_loop: int = option(
        20_000, "actions (all worlds) the RQN trains against the frozen predictor each loop", min=1
    )
    frames_per_loop: int = option(
        20_000, "frames played with the trained agent per loop; each trains the predictor once", min=FRAMES_PER_ACTION
    )
    play_epsilon: float = option(0.05, "epsilon while recording a loop's frames", min=0.0, max=1.0)
    probe_worlds: int = option(
        16, "worlds on which the agent's intrinsic return is measured before and after each agent phase", min=1
    )
    probe_actions: int = option(120, "actions per world of that measurement (0: no measurement)", min=0)


@dataclass
class EpsilonRestartConfig:
    below: float = option(
        0.0, "restart epsilon when the mean intrinsic reward per action falls below this (0: never)", min=0.0
    )
    to: float = option(0.5, "epsilon after a restart", min=0.0, max=1.0)
    patience_chunks: int = option(20, "chunks the intrinsic reward must stay low before a restart", min=1)


@dataclass
class ActiveRolloutConfig(WorkerPoolConfig):
    """The worker pool with the episode length of active learning (a trial)."""

    episode_actions: int = option(
        (TRIAL_FRAMES - OPENING_FRAMES) // FRAMES_PER_ACTION,
        "actions per episode (a trial of 1800 frames); a world then restarts from a new start state",
        min=1,
    )


#: The keys that moved into the ``loop`` and ``rqn`` sections: old top-level key -> new dotted key.
MOVED_KEYS: dict[str, str] = {
    **{key: f"loop.{key}" for key in ("serial", "log_every", "log_every_s", "checkpoint_every", "checkpoint_every_s")},
    **{
        key: f"rqn.{key}"
        for key in ("agent", "epsilon", "replay_capacity", "learn_start", "replay_ratio", "publish_every")
    },
}


@dataclass
class ActiveConfig:
    MOVED_KEYS: ClassVar[dict[str, str]] = MOVED_KEYS

    seed: int = option(0, "random seed of everything")
    run_dir: str = option("runs/active", "run directory")
    method: str = option("concurrent", "who feeds the predictor (physlearn.methods)", choices=METHODS)
    setup: list[Any] = option(
        [0, 3, 0, 3, -3, 0, "B"],
        "the new world [AB, AC, AD, BC, BD, CD, heavy] (the dissertation's first experiment world)",
    )
    frames: int = option(200_000, "budget: fresh frames of experience for the predictor", min=1, max=BUDGET_MAX_FRAMES)
    eval_every: int = option(20_000, "frames of experience between test-loss evaluations", min=1)
    test_trials: int = option(
        20, "held-out test trials of this world (half passive, half with the random interactor)", min=1
    )
    test_samples: int = option(20_000, "test windows scored at each evaluation (a fixed random sample)", min=1)
    test_dir: str = option("", "the world's test set directory, generated there once ('' = <run_dir>/world_test)")
    test_rollouts: int = option(
        256, "open-loop rollouts (30, 60, 120 frames) from the world's test trials scored at each evaluation", min=0
    )
    oracle: bool = option(True, "score our simulator with the true setup on the same test windows once per run")
    agent_checkpoint: str = option(
        "", "pre-trained catch agent (`physlearn agent pretrain-catch`); '' starts the RQN from scratch"
    )
    device: str = device_option()
    threads: int = threads_option(doc="torch threads of the learner (the predictor's and the RQN's)")
    loop: LoopConfig = option(
        LoopConfig(log_every=20_000, log_every_s=5.0, checkpoint_every_s=60.0),
        "the actor-learner loop: workers in this process or on Ray, metric lines and checkpoints",
    )
    rqn: RQNTrainingConfig = option(
        RQNTrainingConfig(
            agent=AgentConfig(target_update_every=50),
            epsilon=EpsilonConfig(start=0.5, decay=0.99, every_episodes=1, floor=0.05),
            replay_capacity=200_000,
            learn_start=2_000,
            replay_ratio=64.0,
            publish_every=10,
        ),
        "how the RQN trains from replay while it plays: a target copy every 50 updates (tens of copies in a unit of "
        "100,000 frames); replay_ratio 64 at batch 512 is one update per 8 actions, all worlds together",
    )
    predictor: OnlinePredictorConfig = option(OnlinePredictorConfig(), "the predictor in the new world")
    intrinsic: IntrinsicConfig = option(IntrinsicConfig(), "intrinsic reward (concurrent: loss drop; separate: loss)")
    epsilon_restart: EpsilonRestartConfig = option(
        EpsilonRestartConfig(), "chapter 7: restart epsilon when the intrinsic reward fades"
    )
    separate: SeparateConfig = option(SeparateConfig(), "the separate framework's loops")
    rollout: ActiveRolloutConfig = option(ActiveRolloutConfig(chunk_actions=16), "rollout workers")
    rqn_overlap: str = option(
        "auto",
        "the RQN's updates for one chunk run in a thread of their own while the predictor learns from the next "
        "(the same updates; the actors see them one chunk later); auto: with Ray workers, never serial",
        choices=["auto", "always", "never"],
    )
    knowledge: KnowledgeConfig = option(
        KnowledgeConfig(), "the ideal observer's knowledge curve from a sample of the played frames"
    )
    identification: IdentificationConfig = option(
        IdentificationConfig(),
        "conditioned predictors: the world inferred online and identification measured (training/world_identification)",
    )
