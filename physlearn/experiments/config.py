"""The comparison's config: which worlds, seeds and methods, how the predictor and catch agent are pre-trained, and
every unit's active-learning settings."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

from physlearn.config import BUDGET_MAX_ACTIONS, BUDGET_MAX_EPOCHS, BUDGET_MAX_SAMPLES, option
from physlearn.data.generate import MAX_FRAMES_PER_TRIAL, MAX_TRIALS
from physlearn.errors import InputError
from physlearn.methods import METHODS
from physlearn.models.factory import KINDS
from physlearn.models.relational import FREE_MOTION
from physlearn.training.active import ActiveConfig
from physlearn.training.intrinsic import IntrinsicConfig
from physlearn.training.knowledge import KnowledgeConfig
from physlearn.world.constants import FRAMES_PER_ACTION, OPENING_FRAMES, TRIAL_FRAMES


@dataclass
class PretrainStageConfig:
    predictor_checkpoint: str = option(
        "", "use this pre-trained predictor; '' pre-trains one in the run directory (below)"
    )
    agent_checkpoint: str = option("", "use this catch agent; '' pre-trains one in the run directory (below)")
    train_trials: int = option(
        200,
        "general training trials for the predictor (random setups, held-out worlds excluded)",
        min=1,
        max=MAX_TRIALS,
    )
    test_trials: int = option(40, "general test trials", min=1, max=MAX_TRIALS)
    frames_per_trial: int = option(1800, "frames per pre-training trial", min=10, max=MAX_FRAMES_PER_TRIAL)
    epochs: int = option(4, "predictor pre-training epochs", min=1, max=BUDGET_MAX_EPOCHS)
    epoch_samples: int = option(100_000, "windows per epoch (0: all)", min=0, max=BUDGET_MAX_SAMPLES)
    batch_size: int = option(64, "predictor pre-training batch", min=1, max=65536)
    lr: float = option(1e-3, "predictor pre-training learning rate", min=0.0)
    kind: str = option("additive", "predictor kind to pre-train (relational learns more)", choices=KINDS)
    hidden: int = option(22, "predictor LSTM hidden size", min=1, max=4096)
    free_motion: str = option(
        "none",
        "relational kind: where the free-motion rule takes the free pucks (none, predict, always; with always the "
        "network learns less of a world's own part)",
        choices=FREE_MOTION,
    )
    conditioned: bool = option(
        False,
        "relational kind: the setup-conditioned predictor reading a world latent z (docs/conditioned.md); each unit "
        "then infers its world online (active.identification)",
    )
    prior_share: float = option(
        0.2, "conditioned: share of pre-training trials whose z is the prior mean (the world unknown)", min=0.0, max=1.0
    )
    catch_actions: int = option(
        1_000_000,
        "budget: environment actions (all worlds) of catch pre-training (a resumed stage continues)",
        min=1,
        max=BUDGET_MAX_ACTIONS,
    )
    catch_minutes: float = option(
        0.0,
        "cap: wall-clock minutes of catch pre-training, over all its runs (0: none); the report says when it cut the "
        "stage",
        min=0.0,
    )
    catch_worlds: int = option(64, "worlds per catch worker", min=1, max=4096)


@dataclass
class CrossPlayConfig:
    """The cross-play test (docs/comparison.md, "Cross-play"): every method's final predictor scored on fresh
    held-out trials of every method's final play in each world."""

    enabled: bool = option(True, "after the units, score every learner on held-out trials of every method's play")
    trials: int = option(
        4,
        "trials each unit's final policy plays in its world (a world's play column holds trials x seeds of them)",
        min=1,
        max=256,
    )
    frames_per_trial: int = option(
        TRIAL_FRAMES,
        "frames of each cross-play trial: 5 opening frames plus 5 per action, rounded down to whole actions (1800: "
        "the length of a test-set trial and of a person's)",
        min=OPENING_FRAMES + FRAMES_PER_ACTION,
        max=MAX_FRAMES_PER_TRIAL,
    )
    samples: int = option(
        5000,
        "windows of a world's play column every learner is scored on (one fixed random sample; 0: all)",
        min=0,
        max=BUDGET_MAX_SAMPLES,
    )


@dataclass
class CompareConfig:
    name: str = option("compare", "the run's name: it writes runs/<name>/ (unless run_dir is set)")
    run_dir: str = option("", "run directory ('' = runs/<name>)")
    worlds: int = option(
        10,
        "held-out world setups (the dissertation's two experiment worlds first, then random ones with forces)",
        min=1,
        max=3645,
    )
    world_seed: int = option(2024, "random seed choosing the random held-out worlds")
    seeds: int = option(2, "random seeds per world and method", min=1, max=1000)
    methods: list[str] = option(list(METHODS), "methods to compare (random is the reference of the table)")
    parallel_units: int = option(
        2, "units run at once (1: each on the Ray actor-learner; more: Ray tasks of 1 CPU)", min=1, max=64
    )
    serial: bool = option(
        False, "no Ray at all: data, catch pre-training and every unit in this process (needs parallel_units: 1)"
    )
    video_actions: int = option(120, "actions of the curious agent's episode in the video (0: no video)", min=0)
    pretrain: PretrainStageConfig = option(PretrainStageConfig(), "pre-training of the predictor and catch agent")
    cross_play: CrossPlayConfig = option(
        CrossPlayConfig(), "the cross-play test: each learner on held-out trials of every method's play"
    )
    active: ActiveConfig = option(
        ActiveConfig(
            frames=100_000,
            eval_every=10_000,
            test_trials=10,
            test_samples=10_000,
            loop=dataclasses.replace(ActiveConfig().loop, log_every_s=10.0, checkpoint_every_s=30.0),
            knowledge=KnowledgeConfig(worlds=2),
        ),
        "every unit's settings (method, setup, seed and run_dir are set per unit)",
    )
    separate_intrinsic: IntrinsicConfig = option(
        IntrinsicConfig(kind="loss", lambda_free=1.0, lambda_held=1.5, extrinsic_weight=0.0),
        "the separate framework's reward: the frozen predictor's loss alone (with the catch reward added, as in the "
        "dissertation, the agent phase kept catching and its curiosity return did not rise)",
    )
    concurrent_intrinsic: IntrinsicConfig = option(
        IntrinsicConfig(kind="loss_drop", lambda_free=1000.0, lambda_held=1500.0),
        "the concurrent framework's reward (loss drop; chapter 7's lambda_r >= 1e3)",
    )
    infogain_intrinsic: IntrinsicConfig = option(
        IntrinsicConfig(kind="info_gain", lambda_free=100.0, lambda_held=150.0),
        "the infogain method's reward (entropy drop, about 0.01 nats an action: scaled to weigh against catch's +5)",
    )

    @property
    def root(self) -> Path:
        return Path(self.run_dir or f"runs/{self.name}")


def validate(config: CompareConfig) -> None:
    """Checks across fields that the typed config cannot make alone; raises :class:`InputError`."""
    if not config.methods:
        raise InputError("methods", "is empty: name at least one method (random is the table's reference)")
    for k, method in enumerate(config.methods):
        if method not in METHODS:
            raise InputError(f"methods[{k}]", f"{method!r} is not one of {', '.join(METHODS)}")
    if len(set(config.methods)) != len(config.methods):
        raise InputError("methods", "lists a method twice")
    if config.serial and config.parallel_units != 1:
        raise InputError("parallel_units", "must be 1 with serial: true (units in parallel are Ray tasks)")
