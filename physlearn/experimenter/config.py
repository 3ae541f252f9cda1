"""The experimenter's training config: the RQN's (replay, learner, exploration), the episodes across worlds, the
learner, the reward and the world variant (docs/experimenter.md)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from physlearn.agents.config import AgentConfig, EpsilonConfig, RQNTrainingConfig
from physlearn.config import option
from physlearn.devices import device_option, threads_option
from physlearn.errors import InputError
from physlearn.experimenter.actions import ACTION_MODES
from physlearn.experimenter.frame import QUESTION_FRAMES
from physlearn.experimenter.learner import LearnerConfig
from physlearn.experimenter.noisy_tv import NoisyTVConfig
from physlearn.experimenter.questions import QUESTIONS
from physlearn.experimenter.rewards import NO_QUESTION_FORM, UNDIRECTED_KINDS, RewardConfig

#: ``questions``: none (the undirected experimenter), random (each episode draws one), or one question for all.
QUESTION_MODES = ("none", "random", *QUESTIONS)


@dataclass
class ExperimenterConfig(RQNTrainingConfig):
    """``physlearn experimenter train``: an RQN that learns, over many random worlds, to experiment."""

    seed: int = option(0, "seed of the worlds, the questions, the RQN and its replay", min=0, max=2**32 - 1)
    run_dir: str = option("runs/experimenter", "run directory (checkpoints, metrics.jsonl, TensorBoard, summary.json)")
    episodes: int = option(400, "budget: episodes, all worlds together (each a new random setup)", min=1)
    max_minutes: float = option(0.0, "cap: wall-clock minutes (0: none); the run then ends and saves", min=0.0)
    worlds: int = option(8, "worlds played at once (each its own setup, its own learner inference)", min=1, max=4096)
    episode_actions: int = option(60, "actions an episode (5 frames each; a whole trial is 360)", min=1, max=100_000)
    questions: str = option(
        "none",
        "none: the reward is about the whole setup; random: each episode asks one question (mass half the time), as "
        "the RQN's input, and the reward is about it only; or one question for every episode (mass, force:AB ..)",
        choices=QUESTION_MODES,
    )
    question_frame: str = option(
        "none",
        "none: the RQN sees the pucks as the world names them; canonical: for a force question on (X, Y) it sees and "
        "acts in a relabelled world where X, Y are A, B (told force:AB), so one experiment serves every pair "
        "(physlearn.experimenter.frame)",
        choices=QUESTION_FRAMES,
    )
    held_out_every: int = option(
        5, "every this many-th setup (of the 3,645, shuffled once) is held out of training for the evaluation", min=2
    )
    exclude_setups: list[Any] = option(
        [], "setups never trained on besides the held-out ones ([f_AB, .., heavy] lists): a judge run's held-out worlds"
    )
    action_mode: str = option(
        "primitive",
        "what the RQN chooses: primitive (one of the 6 actions every action) or skills (one of physlearn.agents."
        "skills.SKILLS every skill_repeat actions, its reward the sum of theirs; docs/experimenter.md)",
        choices=ACTION_MODES,
    )
    skill_repeat: int = option(5, "action_mode skills: actions each chosen skill is held for", min=1, max=1000)
    eval_worlds: int = option(
        16, "held-out worlds the trained agent, random and passive play at the end (0: none)", min=0
    )
    eval_actions: int = option(120, "actions of each evaluation trial", min=1, max=100_000)
    eval_checkpoints: list[int] = option([3, 6, 12, 24, 60, 120], "actions at which the evaluation also scores")
    agent: AgentConfig = option(AgentConfig(batch_size=128), "the RQN and its learner")
    epsilon: EpsilonConfig = option(
        EpsilonConfig(start=1.0, decay=0.99, every_episodes=1, floor=0.05), "exploration over finished episodes"
    )
    replay_capacity: int = option(100_000, "replay size in actions", min=2, max=10_000_000)
    learn_start: int = option(2000, "transitions in replay before the RQN trains", min=1, max=10_000_000)
    replay_ratio: float = option(8.0, "sampled transitions the RQN trains on per action", min=0.0)
    device: str = device_option("cpu", "where the RQN learner computes: auto, cpu or cuda")
    threads: int = threads_option()
    learner: LearnerConfig = option(LearnerConfig(), "the frozen learner whose z is inferred online")
    reward: RewardConfig = option(RewardConfig(), "what the experimenter is rewarded by")
    noisy_tv: NoisyTVConfig = option(NoisyTVConfig(), "the noisy-TV world variant (one puck kicked every frame)")

    def __post_init__(self) -> None:
        if self.reward.kind == "info_gain" and self.noisy_tv.on:
            raise InputError("noisy_tv", "the ideal observer's simulator has no kicks: use another reward.kind")
        if self.reward.kind in UNDIRECTED_KINDS and self.questions != "none":
            raise InputError("questions", NO_QUESTION_FORM)
