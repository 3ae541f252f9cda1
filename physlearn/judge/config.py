"""The judgement run's config: which agents, which held-out worlds and seeds, when judgements are read, and the
learner and ideal observer that read them (docs/judgements.md)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from physlearn.agents.config import EpsilonConfig
from physlearn.config import option
from physlearn.errors import InputError
from physlearn.experimenter.config import ExperimenterConfig
from physlearn.inference.config import InferenceConfig, perceiving_learner
from physlearn.judge.policies import AgentSpec, check_specs
from physlearn.observer.config import ObserverConfig
from physlearn.world.constants import FPS, TRIAL_FRAMES

#: People's reading times (s of world time) the issue asks for.
DEFAULT_TIMES = [5.0, 10.0, 20.0, 30.0, 45.0]
#: The agents of the bare config: the three that need no training but the catch agent's.
DEFAULT_AGENTS = [
    AgentSpec("passive", "passive"),
    AgentSpec("random", "random"),
    AgentSpec("catch", "catch"),
]


def judge_experimenter() -> ExperimenterConfig:
    """The training budget of the experimenters a judge run trains (``experimenter``): the judge is their
    evaluation, so the experimenter's own is off."""
    return ExperimenterConfig(
        episodes=64,
        worlds=8,
        episode_actions=120,
        epsilon=EpsilonConfig(start=1.0, decay=0.95, every_episodes=1, floor=0.05),
        eval_worlds=0,
    )


@dataclass
class JudgeConfig:
    name: str = option("judge", "the run's name: it writes runs/<name>/ (unless run_dir is set)")
    run_dir: str = option("", "run directory ('' = runs/<name>)")
    worlds: int = option(
        20,
        "held-out worlds (the comparison's: the dissertation's two, then random ones with forces)",
        min=1,
        max=3645,
    )
    world_seed: int = option(2024, "random seed choosing the held-out worlds (the comparison's default)")
    seeds: int = option(3, "seeds per world: each a new start state, the same for every agent", min=1, max=1000)
    trial_frames: int = option(
        TRIAL_FRAMES, "frames of the one trial each agent plays a world for (Bramley et al.'s: 1,800)", min=10
    )
    times: list[float] = option(
        list(DEFAULT_TIMES),
        f"seconds of world time ({FPS} frames a second) at which judgements are read; those past the trial's end "
        "are left out (with a note)",
    )
    agents: list[AgentSpec] = option(
        list(DEFAULT_AGENTS),
        "the agents: each {name, kind, checkpoint, ...}; kinds passive, random, random_skills, catch, rqn, "
        "experimenter, encroach, throw, drop (docs/judgements.md, Agents)",
    )
    predictor: str = option(
        "",
        "the learner's conditioned predictor checkpoint; '' a fresh conditioned relational model (with "
        "the default segments learner or learner.gradient.windows free, only its exact free step is used, which "
        "has no weights)",
    )
    learner: InferenceConfig = option(
        perceiving_learner(),
        "the learner that reads z (physlearn.inference); by default the perceiving learner (segments through "
        "perceptual noise calibrated to people's passive judgements): the noise-free learners name every world "
        "from 5 s of watching, so they cannot tell agents apart",
    )
    perceivers: int = option(
        8,
        "the perceiving learner reads each trial as this many perceivers, each through its own perceptual noise on "
        "the same frames, and the scores are their means (as people's accuracy is the mean over participants): "
        "the noise draw is most of a single reading's spread over trials. Reading only: the experimenters train "
        "and play with learner.segments.perceivers (1). The noise-free learners have no noise to draw",
        min=1,
        max=64,
    )
    ideal: ObserverConfig = option(ObserverConfig(), "the ideal observer scoring the same frames")
    ideal_observer: bool = option(
        True, "score the trials' frames with the ideal observer too (about 17-20 CPU-s a 2,700-frame trial)"
    )
    ideal_worlds: int = option(
        0,
        "the ideal observer scores the trials of the first this many worlds only, every agent and seed (0: all)",
        min=0,
    )
    catch_actions: int = option(
        1_000_000, "catch agents with checkpoint '': catch pre-training's actions in the run dir", min=1
    )
    catch_minutes: float = option(15.0, "cap (minutes) of that catch pre-training (0: none)", min=0.0)
    catch_hidden: int = option(64, "that catch agent's hidden size", min=1, max=4096)
    experimenter: ExperimenterConfig = option(
        judge_experimenter(),
        "experimenter agents with checkpoint '': their shared training (episodes, episode_actions, epsilon, reward's "
        "gamma and info_gain_hypotheses ..; physlearn experimenter train's keys). Each agent's reward, reward_scale, "
        "reward_baseline and questions replace reward.kind, reward.scale, reward.baseline and questions; learner is "
        "the judge's (learner, predictor), run_dir is pretrain/<agent>, and the run's held-out worlds are excluded "
        "from training",
    )
    parallel: int = option(
        2,
        "stages (training, play, read) run as this many Ray tasks at once on this machine (1: serial)",
        min=1,
        max=256,
    )
    threads: int = option(1, "torch threads (each task's)", min=1, max=64)

    @property
    def root(self) -> Path:
        return Path(self.run_dir or f"runs/{self.name}")

    def reads_ideal(self, world_index: int) -> bool:
        """Whether the ideal observer reads world ``world_index``'s trials (``ideal_observer``, ``ideal_worlds``)."""
        return self.ideal_observer and (self.ideal_worlds == 0 or world_index < self.ideal_worlds)

    def read_frames(self) -> list[int]:
        """The frame counts (within the trial) at which judgements are read, in order."""
        return [f for f in (round(t * FPS) for t in self.times) if f <= self.trial_frames]


def validate(config: JudgeConfig) -> None:
    """Everything that can be checked before a run starts, as one-line errors."""
    check_specs(config.agents)
    if not config.times:
        raise InputError("times", "name at least one time")
    if any(t <= 0 for t in config.times) or sorted(set(config.times)) != list(config.times):
        raise InputError("times", f"must be positive seconds in increasing order, got {config.times}")
    frames = config.read_frames()
    if not frames:
        raise InputError("times", f"every time is past the trial's end ({config.trial_frames} frames)")
    if frames[0] < 1 or len(set(frames)) < len(frames):
        raise InputError("times", f"fall on frames {frames} at {FPS} a second: each must be a frame of its own, >= 1")
    if config.learner.method == "ideal":
        raise InputError("learner.method", "the ideal observer is scored beside the learner; name a learned method")
    config.ideal.validate()
    if any(spec.kind == "experimenter" and spec.trained_in_run for spec in config.agents):
        from physlearn.judge.pretraining import check_names, experimenter_learner

        experimenter_learner(config)
        check_names(config)
