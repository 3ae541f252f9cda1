"""The active-learning methods, declared: one row a method, and everything that knows a method reads its row.

A row says who plays, what reward it gets, its phases and who learns in each (read by the trainer,
:mod:`physlearn.training.active`, which has no branch on a method's name), and how the comparison shows it: its
role in the report (the baseline every method is paired with, a framework of the dissertation's, a control), its
colour, the figure against the baseline it gets, and which intrinsic config the comparison gives its units. So
adding a method is adding a row. A method's phases run in a cycle (a *loop*, in the dissertation's separate
framework); a phase without a length runs to the budget. The table's order is the order tables and legends show
the methods in. It imports only the shared helpers, so any layer may read it.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass

from physlearn.errors import InputError
from physlearn.world.constants import FRAMES_PER_ACTION

#: Who plays, and the rollout worker policy that plays for it.
PLAYER_POLICY = {"agent": "rqn", "random": "random", "passive": "passive"}


@dataclass(frozen=True)
class Phase:
    """One phase of a method's cycle."""

    name: str
    #: The phase's frames train the predictor (and count as its experience, the budget's unit).
    predictor_learns: bool
    #: The RQN trains from replay during the phase.
    agent_learns: bool
    #: The phase's actions carry the intrinsic reward.
    intrinsic_reward: bool
    #: Epsilon follows the exploration schedule (else the fixed ``separate.play_epsilon``).
    explores: bool = True
    #: The phase's length in frames, from the separate framework's config; None: to the budget.
    length: Callable[[object], int] | None = None


@dataclass(frozen=True)
class BaselineFigure:
    """A report figure of one method against the baseline, mean and 95% band over worlds."""

    #: The file it is drawn into, in the report's directory.
    file: str
    title: str
    caption: str
    #: The loss it shows: "test" (the held-out test loss) or "training" (the loss on the frames as they came).
    loss: str = "test"


@dataclass(frozen=True)
class MethodSpec:
    """One way to feed the predictor in a new world."""

    name: str
    #: Who plays: "agent" (the RQN), "random" or "passive" (the cursor never moves).
    player: str
    #: The intrinsic signal the method rewards (what ``intrinsic.kind: auto`` means); None: none.
    signal: str | None
    phases: tuple[Phase, ...]
    #: Chapter 7's remedy applies: epsilon restarts when the intrinsic reward fades.
    restarts_epsilon: bool = False
    doc: str = ""
    #: Where the frames come from: "own" (the unit's world) or "random" (a random setup per episode: the
    #: ``general`` control arm, whose gain is generic learning).
    worlds: str = "own"
    #: Its role in the report: "framework" (one of the dissertation's), "curious" (another curious agent),
    #: "control", "baseline" (the one every other method is paired with) or "generic" (the control arm on other
    #: worlds whose gain is generic learning, subtracted in the report's last column); one row each of the last two.
    role: str = "control"
    #: Its colour in every figure (a matplotlib colour); None: one from a spare cycle.
    colour: str | None = None
    #: The figure of this method against the baseline that the report draws; None: only the shared figures.
    figure: BaselineFigure | None = None
    #: The comparison config's field with the unit's intrinsic config (e.g. ``separate_intrinsic``); None: the
    #: active config's own.
    intrinsic_field: str | None = None
    #: Who trains it: "active" (:mod:`physlearn.training.active`, in one new world) or "experimenter" (across
    #: worlds, :mod:`physlearn.experimenter`: its signal is one of ``physlearn.experimenter.rewards.REWARD_KINDS``).
    trainer: str = "active"

    @property
    def policy(self) -> str:
        return PLAYER_POLICY[self.player]

    @property
    def agent_learns(self) -> bool:
        return any(phase.agent_learns for phase in self.phases)

    def resolve_signal(self, kind: str) -> str:
        """The intrinsic signal for ``intrinsic.kind`` (``auto``: the method's own); refuses a loss drop
        where a rewarded phase keeps the predictor frozen (there is no update whose drop to measure)."""
        signal = (self.signal or "loss_drop") if kind == "auto" else kind
        frozen = [p.name for p in self.phases if p.intrinsic_reward and not p.predictor_learns]
        if signal == "loss_drop" and frozen:
            raise InputError(
                "intrinsic.kind",
                f"the {self.name} framework rewards the frozen predictor's loss: set intrinsic.kind=loss (or auto)",
            )
        return signal


#: A whole run of playing that only the predictor learns from (no intrinsic reward, no RQN training).
PLAY_ONLY = Phase("play", predictor_learns=True, agent_learns=False, intrinsic_reward=False)
#: A whole run of playing that the predictor and the RQN both learn from, the RQN rewarded by the intrinsic signal.
PLAY_AND_LEARN = Phase("play", predictor_learns=True, agent_learns=True, intrinsic_reward=True)

#: The experimenter's episodes across worlds: the RQN learns from the reward about z; the predictor is frozen.
EXPERIMENT = Phase("experiment", predictor_learns=False, agent_learns=True, intrinsic_reward=True)

METHOD_SPECS: dict[str, MethodSpec] = {
    spec.name: spec
    for spec in (
        MethodSpec(
            "separate",
            player="agent",
            signal="loss",
            phases=(
                Phase(
                    "agent",
                    predictor_learns=False,
                    agent_learns=True,
                    intrinsic_reward=True,
                    length=lambda s: s.agent_actions_per_loop * FRAMES_PER_ACTION,
                ),
                Phase(
                    "play",
                    predictor_learns=True,
                    agent_learns=False,
                    intrinsic_reward=False,
                    explores=False,
                    length=lambda s: s.frames_per_loop,
                ),
            ),
            role="framework",
            colour="tab:blue",
            figure=BaselineFigure(
                "separate_vs_random.png",
                "Separate framework vs random agent",
                "Separate framework vs random agent (Figure 6.3's counterpart; band over worlds)",
            ),
            intrinsic_field="separate_intrinsic",
            doc="dissertation 5.1: loops of training the RQN against the frozen predictor's loss, then playing with it",
        ),
        MethodSpec(
            "concurrent",
            player="agent",
            signal="loss_drop",
            phases=(PLAY_AND_LEARN,),
            restarts_epsilon=True,
            role="framework",
            colour="tab:green",
            figure=BaselineFigure(
                "concurrent.png",
                "Concurrent training: curious agent vs random agent",
                "Concurrent framework vs random agent (Figure 6.4's counterpart; band over worlds)",
                loss="training",
            ),
            intrinsic_field="concurrent_intrinsic",
            doc="dissertation 5.2: the RQN plays, rewarded by each action's loss drop, and learns as it plays",
        ),
        MethodSpec(
            "infogain",
            player="agent",
            signal="info_gain",
            phases=(PLAY_AND_LEARN,),
            role="curious",
            intrinsic_field="infogain_intrinsic",
            doc="the RQN plays, rewarded by the ideal observer's entropy drop (Li et al. 2019); the predictor learns "
            "as in concurrent",
        ),
        *(
            MethodSpec(
                name,
                player="agent",
                signal=signal,
                phases=(EXPERIMENT,),
                role="curious",
                trainer="experimenter",
                doc=f"the experimenter (across worlds, the learner frozen, z inferred online), rewarded by {doc}",
            )
            for name, signal, doc in (
                ("id_progress", "id_progress", "the drop in the learner's posterior entropy about the setup"),
                (
                    "gamma_progress",
                    "gamma_progress",
                    "gamma-progress on the predictor's loss over its z (Kim et al. 2020)",
                ),
                (
                    "latent_loss",
                    "loss",
                    "the dissertation's loss over its z: the newest windows' loss under the z before them",
                ),
                (
                    "latent_loss_drop",
                    "loss_drop",
                    "the dissertation's loss drop over its z: the loss under the z before minus after",
                ),
                ("ideal_gain", "info_gain", "the ideal observer's entropy drop (the upper reference)"),
            )
        ),
        MethodSpec(
            "catch",
            player="agent",
            signal=None,
            phases=(PLAY_ONLY,),
            doc="the control of curiosity: the pre-trained catch agent plays on (epsilon-greedy on the same schedule), "
            "with no intrinsic reward and no RQN updates",
        ),
        MethodSpec(
            "random",
            player="random",
            signal=None,
            phases=(PLAY_ONLY,),
            role="baseline",
            colour="tab:orange",
            doc="a random agent plays",
        ),
        MethodSpec(
            "passive",
            player="passive",
            signal=None,
            phases=(PLAY_ONLY,),
            colour="tab:gray",
            doc="the cursor never moves: pure observation",
        ),
        MethodSpec(
            "general",
            player="random",
            signal=None,
            phases=(PLAY_ONLY,),
            worlds="random",
            role="generic",
            doc="control arm: a random agent in other, random worlds (a new setup per episode); cancels generic gains",
        ),
    )
}

#: Every method active learning trains, in display order (the table's order: the dissertation's 5.1, 5.2, then the
#: others).
METHODS = tuple(name for name, spec in METHOD_SPECS.items() if spec.trainer == "active")
#: The experimenter's methods (:mod:`physlearn.experimenter`), trained across worlds: one a reward kind.
EXPERIMENTER_METHODS = tuple(name for name, spec in METHOD_SPECS.items() if spec.trainer == "experimenter")
#: The method every other one is compared against (the row whose role is "baseline").
(BASELINE,) = (name for name, spec in METHOD_SPECS.items() if spec.role == "baseline")
#: The control arm that continues the predictor on other, random worlds (the row whose role is "generic"): gains
#: minus its gain cancel generic learning.
(GENERAL,) = (name for name, spec in METHOD_SPECS.items() if spec.role == "generic")
#: Methods whose agent is curious (an RQN rewarded by an intrinsic signal): the ones worth a video.
CURIOUS_METHODS = tuple(name for name in METHODS if METHOD_SPECS[name].player == "agent" and METHOD_SPECS[name].signal)
#: Methods where the RQN agent plays (curious or not): the ones that need the pre-trained catch agent.
AGENT_METHODS = tuple(name for name in METHODS if METHOD_SPECS[name].player == "agent")


def method_order(methods: Iterable[str]) -> list[str]:
    """The table's methods in display order, then any others alphabetically (read at call time, so a row added
    to the table is placed without any other change)."""
    present = set(methods)
    return [m for m in METHOD_SPECS if m in present] + sorted(present - set(METHOD_SPECS))
