"""The active-learning methods, declared: who plays, what reward it gets, its phases, and who learns in each.

A method is one row of :data:`METHOD_SPECS`; the trainer (:mod:`physlearn.training.active`) reads
the row and has no branch on a method's name, so adding a method is adding a row (and its name to
nothing else). A method's phases run in a cycle (a *loop*, in the dissertation's separate
framework); a phase without a length runs to the budget.
"""

from __future__ import annotations

from collections.abc import Callable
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
            doc="dissertation 5.1: loops of training the RQN against the frozen predictor's loss, then playing with it",
        ),
        MethodSpec(
            "concurrent",
            player="agent",
            signal="loss_drop",
            phases=(PLAY_AND_LEARN,),
            restarts_epsilon=True,
            doc="dissertation 5.2: the RQN plays, rewarded by each action's loss drop, and learns as it plays",
        ),
        MethodSpec(
            "infogain",
            player="agent",
            signal="info_gain",
            phases=(PLAY_AND_LEARN,),
            doc="the RQN plays, rewarded by the ideal observer's entropy drop (Li et al. 2019); the predictor learns "
            "as in concurrent",
        ),
        MethodSpec(
            "catch",
            player="agent",
            signal=None,
            phases=(PLAY_ONLY,),
            doc="the control of curiosity: the pre-trained catch agent plays on (epsilon-greedy on the same schedule), "
            "with no intrinsic reward and no RQN updates",
        ),
        MethodSpec("random", player="random", signal=None, phases=(PLAY_ONLY,), doc="a random agent plays"),
        MethodSpec(
            "passive",
            player="passive",
            signal=None,
            phases=(PLAY_ONLY,),
            doc="the cursor never moves: pure observation",
        ),
        MethodSpec(
            "general",
            player="random",
            signal=None,
            phases=(PLAY_ONLY,),
            worlds="random",
            doc="control arm: a random agent in other, random worlds (a new setup per episode); cancels generic gains",
        ),
    )
}
METHODS = tuple(METHOD_SPECS)
