"""What the experimenter's RQN chooses: a primitive action every action, or a skill held for ``skill_repeat`` actions.

``action_mode: primitive`` (the default): the RQN's Q-values are the six actions of
:class:`~physlearn.world.cursor.Action`, one chosen every action (5 frames). An experiment (reach a puck, grab it,
bring it to another or throw it, release, then watch) is dozens of such actions, beyond what epsilon-greedy finds
or a discount of 0.9 sees.

``action_mode: skills``: its Q-values are the skills of :mod:`physlearn.agents.skills` (``SKILLS``: wait, reach a
puck, bring the held one to a puck, throw it at one, release), one chosen every ``skill_repeat`` actions and held
for them; each action is ``skill_actions(skill, the last action's frames)``, so the skill steers on what it sees.
A decision's reward is the sum of its actions' rewards and the discount is per decision: an experiment is a few
decisions.
"""

from __future__ import annotations

import numpy as np

from physlearn.errors import InputError
from physlearn.world.cursor import N_ACTIONS, Action

#: ``action_mode``: what one of the RQN's choices is.
ACTION_MODES = ("primitive", "skills")
PRIMITIVE = "primitive"
SKILLS_MODE = "skills"


def _skills():
    """The skills module, imported on first use (primitive mode never needs it)."""
    from physlearn.agents import skills

    return skills


class Choices:
    """How the RQN's choices become primitive actions: ``n`` choices, each held for ``repeat`` actions."""

    def __init__(self, mode: str = PRIMITIVE, repeat: int = 1):
        if mode not in ACTION_MODES:
            raise InputError("action_mode", f"must be one of {', '.join(ACTION_MODES)}, got {mode!r}")
        self.mode = mode
        #: Actions a choice is held for (1 in primitive mode, whatever ``skill_repeat`` says).
        self.repeat = int(repeat) if mode == SKILLS_MODE else 1
        if self.repeat < 1:
            raise InputError("skill_repeat", f"must be at least 1, got {repeat}")
        #: The choices' names: the actions', or the skills'.
        self.names: tuple[str, ...] = tuple(_skills().SKILLS) if mode == SKILLS_MODE else tuple(a.name for a in Action)

    @property
    def n(self) -> int:
        """The RQN's Q-values: one per choice."""
        return len(self.names)

    @property
    def skills(self) -> bool:
        return self.mode == SKILLS_MODE

    def actions(self, choices: np.ndarray, obs: np.ndarray) -> np.ndarray:
        """The primitive actions (n,) int64 for ``choices`` (n,) in worlds whose latest frames are ``obs`` (n, F, 22):
        the choices themselves, or each skill's action now (the skills read the cursor's velocity off the last two
        frames)."""
        choices = np.asarray(choices, dtype=np.int64)
        if not self.skills:
            return choices
        actions = np.asarray(_skills().skill_actions(choices, np.asarray(obs)), dtype=np.int64)
        if actions.shape != choices.shape or (len(actions) and (actions.min() < 0 or actions.max() >= N_ACTIONS)):
            raise ValueError(f"skill_actions gave {actions!r} for skills {choices!r}")
        return actions

    def decisions(self, actions: int) -> int:
        """Decisions in ``actions`` actions (the last one may be held for fewer)."""
        return -(-int(actions) // self.repeat)

    def meta(self) -> dict:
        """What a checkpoint records, so that whoever plays it chooses as it learnt to (:func:`from_meta`)."""
        return {"action_mode": self.mode, "skill_repeat": self.repeat, "choices": list(self.names)}


def from_meta(meta: dict, source: str) -> Choices:
    """The :class:`Choices` a checkpoint's metadata records (none recorded: primitive, as before skills); an
    :class:`InputError` naming ``source`` if its skills are not this package's."""
    choices = Choices(meta.get("action_mode", PRIMITIVE), meta.get("skill_repeat", 1))
    recorded = meta.get("choices")
    if recorded is not None and tuple(recorded) != choices.names:
        raise InputError(
            source, f"was trained on the choices {list(recorded)}, this package has {list(choices.names)}: train again"
        )
    return choices


class HeldChoice:
    """A trial policy's choice in every world, held for ``choices.repeat`` actions: ``act`` asks ``choose`` for new
    choices at the trial's first action and every ``repeat``-th after, and turns the choice in force into actions."""

    def __init__(self, choices: Choices):
        self.choices = choices
        self.played = 0
        self.current: np.ndarray | None = None

    def reset(self) -> None:
        self.played = 0
        self.current = None

    def act(self, choose, obs: np.ndarray) -> np.ndarray:
        """The actions (n,) for worlds whose latest frames are ``obs`` (n, F, 22); ``choose()`` gives (n,) choices."""
        if self.current is None or self.played % self.choices.repeat == 0:
            self.current = np.asarray(choose(), dtype=np.int64)
        self.played += 1
        return self.choices.actions(self.current, obs)
