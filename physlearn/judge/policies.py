"""What plays a judged trial: one interface for every agent, and the agent specs that name one.

A :class:`TrialPolicy` plays ``n_worlds`` worlds side by side for one trial: ``reset(n_worlds, questions)`` starts
it (``questions``: per world the question it will be asked, ``mass`` or ``force:AB`` ..
(:func:`~physlearn.judge.judging.question_name`), or ``None``; a
question-directed agent plays for it, the others ignore it) and ``act(frames)`` maps each world's current
observation, as :class:`~physlearn.envs.episodes.EpisodeBatch` records it (``obs``: the last action's 5 frames,
(n, 5, 22) float32), to one int64 action index per world.

An agent is named by an :class:`AgentSpec` (``name``, ``kind``, ``checkpoint``):

* ``passive``: never acts (the cursor rests), as Bramley et al.'s passive viewers' videos;
* ``random``: uniform random actions (:class:`~physlearn.agents.random_agent.RandomAgent`);
* ``random_skills``: a uniformly random skill (:data:`~physlearn.agents.skills.SKILLS`) every ``skill_repeat``
  actions: what a skills experimenter plays before it learns, so what its training added can be told from what
  the skills give (:class:`~physlearn.experimenter.play.RandomSkillPolicy`);
* ``catch``: the catch-pretrained RQN (a ``pretrain-catch`` checkpoint; ``checkpoint: ''`` pre-trains one in the
  run directory, :mod:`physlearn.judge.pretraining`);
* ``rqn``: any RQN checkpoint (``{"network": state dict}``: catch pre-training's, ``train``'s, figure 6.3's);
* ``encroach``, ``throw``, ``drop``: the scripted experimenters (:mod:`physlearn.agents.experiments`): people's two
  experiments and a short bring-and-release, played with the stateless skills, no training; the headroom check
  (docs/judgements.md);
* ``experimenter``: ``physlearn.experimenter.load_policy(checkpoint)``, imported only for this kind, which returns
  a :class:`TrialPolicy` itself; ``checkpoint: ''`` trains one in the run directory against the judge's own learner
  (:mod:`physlearn.judge.pretraining`), on the reward ``reward`` names (``reward_scale`` times it, less a passive
  twin's with ``reward_baseline: passive``) and, with ``questions: random``, directed at a question drawn per
  training episode (in the judge, the trial's).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

from physlearn.agents.experiments import EXPERIMENTS, ScriptedExperimenter
from physlearn.agents.random_agent import RandomAgent
from physlearn.agents.rqn import RQNActor, check_shape, shape_of
from physlearn.config import option
from physlearn.envs.episodes import none_actions
from physlearn.errors import InputError
from physlearn.runs import load_checkpoint

KINDS = ("passive", "random", "random_skills", "catch", "rqn", "experimenter") + EXPERIMENTS
#: The kinds that need a checkpoint (catch and experimenter may leave it empty: the judge trains one).
NEEDS_CHECKPOINT = ("rqn",)
#: The kinds the judge trains itself when their checkpoint is empty.
TRAINED_IN_RUN = ("catch", "experimenter")


@runtime_checkable
class TrialPolicy(Protocol):
    """Plays n worlds for one trial (module doc)."""

    name: str

    def reset(self, n_worlds: int, questions: list | None) -> None:
        """Start a trial in ``n_worlds`` worlds; ``questions`` per world (or None) is what each will be asked."""

    def act(self, frames: np.ndarray) -> np.ndarray:
        """Each world's observation (n, 5, 22) -> one int64 action index per world."""


@dataclass
class AgentSpec:
    """One agent of a judgement run."""

    name: str = option("agent", "the agent's name in the report (unique within a run)")
    kind: str = option("passive", "what plays: " + ", ".join(KINDS), choices=KINDS)
    checkpoint: str = option(
        "", "rqn, experimenter: the checkpoint; catch, experimenter: '' trains one in the run dir (pretrain/<name>)"
    )
    epsilon: float = option(0.0, "rqn, catch: share of random actions (0: greedy)", min=0.0, max=1.0)
    skill_repeat: int = option(6, "random_skills: actions each drawn skill is held for", min=1, max=1000)
    reward: str = option(
        "",
        "experimenter with checkpoint '': the reward kind it trains on (physlearn.experimenter.rewards: id_progress, "
        "gamma_progress, info_gain ..); '' the experimenter section's reward.kind",
    )
    reward_scale: float = option(1.0, "experimenter with checkpoint '': the reward is this times the signal", min=0.0)
    questions: str = option(
        "none",
        "experimenter with checkpoint '': none (its reward is about the whole setup) or random (each training episode "
        "asks a question, the agent's input, and pays progress on it; in the judge it is told the trial's)",
        choices=("none", "random"),
    )
    reward_baseline: str = option(
        "",
        "experimenter with checkpoint '': none (its signal paid as it is) or passive (minus a passive twin's, the "
        "same world from the same start: physlearn.experimenter.baseline); '' the experimenter section's "
        "reward.baseline",
    )
    question_frame: str = option(
        "",
        "experimenter with checkpoint '': none or canonical (for a force question it sees and acts with the asked "
        "pair as A, B: physlearn.experimenter.frame); '' the experimenter section's question_frame; a checkpoint is "
        "always played in the frame it was trained in",
    )

    @property
    def trained_in_run(self) -> bool:
        """Whether the judge trains this agent in its run directory (a catch or experimenter with no checkpoint)."""
        return self.kind in TRAINED_IN_RUN and not self.checkpoint


class PassivePolicy:
    """No action in any world: the worlds run on their own."""

    def __init__(self, name: str = "passive"):
        self.name = name
        self.n_worlds = 0

    def reset(self, n_worlds: int, questions: list | None) -> None:
        self.n_worlds = n_worlds

    def act(self, frames: np.ndarray) -> np.ndarray:
        return none_actions(len(frames))


class RandomPolicy:
    """Uniform random actions, the same sequence for one seed whatever the questions."""

    def __init__(self, name: str = "random", seed: int = 0):
        self.name = name
        self.seed = seed
        self.agent = RandomAgent(seed)

    def reset(self, n_worlds: int, questions: list | None) -> None:
        self.agent = RandomAgent(self.seed)

    def act(self, frames: np.ndarray) -> np.ndarray:
        return np.asarray(self.agent.select_action(frames), dtype=np.int64)


class RQNPolicy:
    """An RQN's epsilon-greedy play from its network's weights."""

    def __init__(self, name: str, network: dict, epsilon: float = 0.0, seed: int = 0):
        self.name = name
        self.epsilon = epsilon
        self.seed = seed
        self.actor = RQNActor(shape_of(network)["hidden"], seed=seed)
        self.actor.network.load_state_dict(network)

    def reset(self, n_worlds: int, questions: list | None) -> None:
        self.actor.rng = np.random.default_rng(self.seed)

    def act(self, frames: np.ndarray) -> np.ndarray:
        return np.asarray(self.actor.select_action(frames.astype(np.float32), self.epsilon), dtype=np.int64)


def rqn_weights(path: str, field: str) -> dict:
    """The RQN network's state dict in a checkpoint; anything else is an :class:`InputError` naming ``field``."""
    try:
        tensors, _ = load_checkpoint(path)
    except InputError as exc:
        raise InputError(field, f"{path}: {exc.problem}") from None
    network = tensors.get("network") if isinstance(tensors, dict) else None
    if not isinstance(network, dict):
        raise InputError(field, f"{path} is not an RQN checkpoint (no network)")
    check_shape(network, None, field)
    return network


def check_specs(specs: list[AgentSpec]) -> None:
    """Names unique and non-empty, and every kind that needs a checkpoint given one (before anything runs)."""
    if not specs:
        raise InputError("agents", "name at least one agent")
    seen: set[str] = set()
    for k, spec in enumerate(specs):
        where = f"agents[{k}]"
        if not spec.name or not spec.name.replace("_", "").replace("-", "").isalnum():
            raise InputError(f"{where}.name", f"must be letters, digits, '-' or '_', got {spec.name!r}")
        if spec.name in seen:
            raise InputError(f"{where}.name", f"{spec.name!r} is named twice")
        seen.add(spec.name)
        if spec.kind in NEEDS_CHECKPOINT and not spec.checkpoint:
            raise InputError(f"{where}.checkpoint", f"kind {spec.kind} needs a checkpoint")
        trained_here = spec.kind == "experimenter" and spec.trained_in_run
        trains = (
            spec.reward
            or spec.questions != "none"
            or spec.reward_scale != 1.0
            or spec.reward_baseline
            or spec.question_frame
        )
        if not trained_here and trains:
            raise InputError(
                f"{where}.reward",
                "reward, reward_scale and questions (and reward_baseline, question_frame) train an experimenter with "
                "checkpoint '' only",
            )
        if trained_here and spec.question_frame:
            from physlearn.experimenter.frame import check_frame

            check_frame(spec.question_frame, f"{where}.question_frame")
        if trained_here and spec.reward_baseline:
            from physlearn.experimenter.rewards import BASELINES

            if spec.reward_baseline not in BASELINES:
                raise InputError(
                    f"{where}.reward_baseline", f"{spec.reward_baseline!r}: choose from {', '.join(BASELINES)}"
                )
        if trained_here and spec.reward:
            from physlearn.experimenter.rewards import NO_QUESTION_FORM, REWARD_KINDS, UNDIRECTED_KINDS

            if spec.reward not in REWARD_KINDS:
                raise InputError(f"{where}.reward", f"{spec.reward!r}: choose from {', '.join(REWARD_KINDS)}")
            if spec.reward in UNDIRECTED_KINDS and spec.questions != "none":
                raise InputError(f"{where}.questions", NO_QUESTION_FORM)


def build_policy(spec: AgentSpec, seed: int, field: str = "agent", checkpoint: str | None = None) -> TrialPolicy:
    """The :class:`TrialPolicy` ``spec`` names, seeded by ``seed``; ``checkpoint`` replaces the spec's (a catch agent
    the run pre-trained)."""
    path = checkpoint if checkpoint is not None else spec.checkpoint
    if spec.kind == "passive":
        return PassivePolicy(spec.name)
    if spec.kind == "random":
        return RandomPolicy(spec.name, seed)
    if spec.kind == "random_skills":
        return random_skills_policy(spec.name, spec.skill_repeat, seed)
    if spec.kind in ("catch", "rqn"):
        return RQNPolicy(spec.name, rqn_weights(path, f"{field}.checkpoint"), spec.epsilon, seed)
    if spec.kind in EXPERIMENTS:
        return ScriptedExperimenter(spec.name, spec.kind)
    if spec.kind == "experimenter":
        return experimenter_policy(spec.name, path, f"{field}.checkpoint")
    raise InputError(f"{field}.kind", f"{spec.kind!r}: choose from {', '.join(KINDS)}")


def random_skills_policy(name: str, repeat: int, seed: int) -> Any:
    """Random skills every ``repeat`` actions (imported here, as :func:`experimenter_policy`)."""
    from physlearn.experimenter.actions import SKILLS_MODE, Choices
    from physlearn.experimenter.play import RandomSkillPolicy

    policy = RandomSkillPolicy(Choices(SKILLS_MODE, repeat), seed)
    policy.name = name
    return policy


def experimenter_policy(name: str, path: str, field: str) -> Any:
    """``physlearn.experimenter.load_policy(path)`` (imported here, so the other kinds never load the package)."""
    from physlearn.experimenter import load_policy

    policy = load_policy(path)
    if not isinstance(policy, TrialPolicy):
        raise InputError(field, f"{path}: physlearn.experimenter.load_policy gave no TrialPolicy")
    policy.name = name
    return policy
