"""The policies a rollout worker can play, as objects with one interface: the RQN actor, a random and a passive one.

Each has ``select_action(states, epsilon)`` (one action per world for states ``(M, 5, 22)``), ``update(version,
handle)`` (pull published weights; True if it pulled) and ``version`` (the weights version it acts with; -1 for
the policies that have none). A worker is told a policy by name (:data:`POLICIES`, a name travels to a Ray actor
as plain data) and builds it with :func:`make_policy`, so adding a policy is adding a class and a row here.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import numpy as np

from physlearn.agents.random_agent import RandomAgent
from physlearn.agents.rqn import RQNActor
from physlearn.world.cursor import Action


class Policy(Protocol):
    """What a rollout worker plays with."""

    version: int

    def select_action(self, states: np.ndarray, epsilon: float = 0.0) -> np.ndarray: ...

    def update(self, version: int | None = None, handle=None) -> bool: ...


class PassiveAgent:
    """The cursor never moves: NONE for every world, every action (pure observation); learns nothing."""

    version = -1

    def __init__(self, seed: int = 0):
        self._none: np.ndarray | None = None

    def select_action(self, states: np.ndarray, epsilon: float = 0.0) -> np.ndarray:
        if self._none is None or len(self._none) != len(states):
            self._none = np.full(len(states), int(Action.NONE), dtype=np.int64)
        return self._none

    def update(self, *args, **kwargs) -> bool:
        """Nothing to pull (False: no weights were pulled)."""
        return False


def _rqn(hidden: int, seed: int, client) -> Policy:
    return RQNActor(hidden, seed=seed, client=client)


def _random(hidden: int, seed: int, client) -> Policy:
    return RandomAgent(seed)


def _passive(hidden: int, seed: int, client) -> Policy:
    return PassiveAgent(seed)


#: Policy name -> how a worker builds it from (RQN hidden size, seed, weights client).
POLICIES: dict[str, Callable[[int, int, object], Policy]] = {"rqn": _rqn, "random": _random, "passive": _passive}


def make_policy(name: str, hidden: int, seed: int, client=None) -> Policy:
    """The policy called ``name`` (:data:`POLICIES`); ``client`` brings published weights to the RQN actor."""
    if name not in POLICIES:
        raise ValueError(f"policy must be one of {tuple(POLICIES)}, got {name!r}")
    return POLICIES[name](hidden, seed, client)
