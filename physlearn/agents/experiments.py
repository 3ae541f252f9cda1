"""Scripted experimenters: people's two experiments played with the skills, the headroom check of the judge.

Bramley et al.'s (2018) active people encroached (brought two pucks together) in most control periods of force
trials and threw, launched or shook pucks for mass. These agents do the same with
:mod:`physlearn.agents.skills`, a small state machine per world choosing the skill each action:

* **encroach**: reach puck X, bring it to rest near Y (``bring_to_Y``) and hold it there ``hold_actions``, let go,
  rest ``rest_actions`` with the cursor idle (the pair's free interaction), then the next pair. On a force
  question about XY it only plays that pair, holding X and Y by turns; otherwise (a mass question, or none) it
  cycles over the six pairs.
* **throw**: reach puck X, throw it at Y (``throw_at_Y``, let go by the skill once aimed and fast; after
  ``throw_actions`` let go anyway), rest ``throw_rest_actions``, next pair: collisions between pucks are the mass
  evidence. Directed as encroach is.
* **drop**: reach puck X, bring it towards Y for only ``drop_actions`` (1 s), let go wherever it is, rest
  ``drop_rest_actions`` (1.5 s), next pair. Short carries let go near another puck, so both then move freely
  under the near-range force: the perceiving learner reads free motion, and a held puck shows it nothing.
  Directed as encroach is.

A puck not reached within ``reach_actions`` is given up for the next pair (it flew off, or the cursor is stuck).
The default lengths make a cycle of about 13 s, so a 45 s trial has three or four control periods, as people's
2.5-3.9 (docs/judgements.md, "Headroom: scripted experiments").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from physlearn.agents.skills import skill_actions, skill_index
from physlearn.world.constants import PUCK_NAMES
from physlearn.world.layout import VEL, held_puck, puck_view

#: The pairs in the order the undirected agents cycle them: every puck in the first two, then the rest.
PAIR_CYCLE = ((0, 1), (2, 3), (0, 2), (1, 3), (0, 3), (1, 2))
EXPERIMENTS = ("encroach", "throw", "drop")
#: m/s: encroach's let-go speed, under the strategy coder's FAST_RELEASE (1.5) with a margin.
RELEASE_SPEED = 0.7
REACH, ACT, REST = 0, 1, 2


@dataclass(frozen=True)
class Timing:
    """Phase lengths in actions (12 a second)."""

    reach_actions: int = 60
    hold_actions: int = 100
    throw_actions: int = 60
    rest_actions: int = 48
    #: After the hold, encroach lets go once the held puck is slower than RELEASE_SPEED, waiting at most this long
    #: (a fast release would be coded a throw).
    settle_actions: int = 24
    #: A throw's period is short: a longer rest keeps throw's periods a trial near people's.
    throw_rest_actions: int = 120
    #: drop: a 1 s carry and a 1.5 s rest, the timing of the experimenter's hand script (docs/experimenter.md,
    #: "What the skills give before any learning"; on the judge's worlds it does not beat passive play either).
    drop_actions: int = 12
    drop_rest_actions: int = 18

    def act_actions(self, experiment: str) -> int:
        """How long the experiment acts on the grabbed puck before letting go."""
        return {"encroach": self.hold_actions, "throw": self.throw_actions, "drop": self.drop_actions}[experiment]

    def rest_after(self, experiment: str) -> int:
        """How long the experiment rests, cursor idle, after letting go."""
        return {"encroach": self.rest_actions, "throw": self.throw_rest_actions, "drop": self.drop_rest_actions}[
            experiment
        ]


def question_pair(question: str | None) -> tuple[int, int] | None:
    """The pair (i, j) a ``force:XY`` question names, else None."""
    if not question or not question.startswith("force:"):
        return None
    first, second = question.split(":", 1)[1]
    return PUCK_NAMES.index(first), PUCK_NAMES.index(second)


def _skills_named(verb: str) -> np.ndarray:
    return np.array([skill_index(f"{verb}_{name}") for name in PUCK_NAMES])


_REACH_SKILL = _skills_named("reach")
_BRING_SKILL = _skills_named("bring_to")
_THROW_SKILL = _skills_named("throw_at")
#: The skill an experiment plays, per target puck, while holding the grabbed one.
_ACT_SKILL = {"encroach": _BRING_SKILL, "throw": _THROW_SKILL, "drop": _BRING_SKILL}
_WAIT = skill_index("wait")
_RELEASE = skill_index("release")


class ScriptedExperimenter:
    """A :class:`~physlearn.judge.policies.TrialPolicy` playing one of :data:`EXPERIMENTS` in every world."""

    def __init__(self, name: str, experiment: str, timing: Timing = Timing()):
        if experiment not in EXPERIMENTS:
            raise ValueError(f"experiment {experiment!r}: choose from {', '.join(EXPERIMENTS)}")
        self.name = name
        self.experiment = experiment
        self.timing = timing
        self.reset(0, None)

    def reset(self, n_worlds: int, questions: list | None) -> None:
        questions = questions if questions is not None else [None] * n_worlds
        self.cycles = [self._cycle(question_pair(q)) for q in questions]
        self.step = np.zeros(n_worlds, dtype=np.int64)  # index into the world's cycle
        self.phase = np.full(n_worlds, REACH)
        self.count = np.zeros(n_worlds, dtype=np.int64)  # actions in the phase so far

    @staticmethod
    def _cycle(pair: tuple[int, int] | None) -> list[tuple[int, int]]:
        """(held, target) in the order the world plays them: the asked pair by turns, or every pair."""
        if pair is not None:
            return [pair, pair[::-1]]
        return [p if k % 2 == 0 else p[::-1] for k, p in enumerate(PAIR_CYCLE)]

    def _pair(self, world: int) -> tuple[int, int]:
        cycle = self.cycles[world]
        return cycle[self.step[world] % len(cycle)]

    def _next(self, world: int) -> None:
        self.step[world] += 1
        self.phase[world], self.count[world] = REACH, 0

    def _choose(self, world: int, held: int, held_speed: float) -> int:
        """The world's skill this action, after moving its state machine on."""
        timing, phase, count = self.timing, self.phase[world], self.count[world]
        grab, target = self._pair(world)
        if phase == REACH:
            if held == grab:
                phase, count = ACT, 0
            elif count >= timing.reach_actions:
                self._next(world)
                return self._choose(world, held, held_speed)
        elif phase == ACT:
            if self.experiment == "encroach" and held == grab and count >= timing.hold_actions:
                settled = held_speed < RELEASE_SPEED or count >= timing.hold_actions + timing.settle_actions
                if not settled:
                    self.count[world] += 1
                    return _WAIT
            if held != grab or count >= timing.act_actions(self.experiment):
                self.phase[world], self.count[world] = REST, 1
                return _RELEASE if held >= 0 else _WAIT
        elif count >= timing.rest_after(self.experiment):
            self._next(world)
            return self._choose(world, held, held_speed)
        self.phase[world], self.count[world] = phase, count + 1
        if phase == REACH:
            return int(_REACH_SKILL[grab])
        if phase == ACT:
            return int(_ACT_SKILL[self.experiment][target])
        return _RELEASE if held >= 0 else _WAIT

    def act(self, frames: np.ndarray) -> np.ndarray:
        """Each world's observation (n, 5, 22) -> one action per world."""
        last = np.asarray(frames)[:, -1]
        held = held_puck(last)
        speed = np.linalg.norm(puck_view(last)[np.arange(len(last)), np.maximum(held, 0)][:, VEL], axis=-1)
        skills = np.array([self._choose(k, int(h), float(v)) for k, (h, v) in enumerate(zip(held, speed))])
        return skill_actions(skills, frames)
