"""Agents: the recurrent Q-network (RQN) agent, its epsilon schedule, its DQN learner and a random agent.

Interfaces are Acme-like and tiny: an actor has ``select_action`` / ``observe`` / ``update``;
a learner has ``step(batch) -> metrics`` and ``get_state`` / ``set_state``.
"""

from physlearn.agents.epsilon import EpsilonSchedule
from physlearn.agents.random_agent import RandomAgent
from physlearn.agents.rqn import RQNActor, RQNetwork

__all__ = ["EpsilonSchedule", "RandomAgent", "RQNActor", "RQNetwork"]
