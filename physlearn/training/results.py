"""What a run of active learning returns: a typed record of its counters, its measures and its curve.

:meth:`ActiveResult.to_dict` flattens it into the one dict a unit's ``summary.json`` and ``physlearn train``'s last
line have always held (the same keys in the same order), so readers of those files see no change.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

from physlearn.training.loop import RunCounters
from physlearn.training.phases import ActiveCounters


@dataclass
class AgentCounts:
    """How much the RQN trained."""

    rqn_updates: int
    target_copies: int
    #: Actions (transitions, all worlds) of phases where the RQN trains.
    agent_actions: int
    rqn_updates_per_agent_action: float


@dataclass
class ActiveResult:
    """One active-learning run's result (:meth:`~physlearn.training.active.ActiveTrainer.train`)."""

    #: Why it ended: "budget", "stopped" (a signal), or what an observer asked (``request_stop``).
    reason: str
    #: The last evaluation's numbers as flat keys: ``final_test_loss``, ``final_contact_loss``,
    #: ``final_rollout_error_m_<horizon>``, and the oracle's ``oracle_*`` (where measured).
    measures: dict[str, float | None]
    #: The learning curve's columns (``frames``, ``test_loss``, ``free_flight_loss``, ...), as in ``curve.json``.
    curve: dict[str, Any]
    counters: RunCounters
    progress: ActiveCounters
    #: Rollout workers restarted by Ray.
    restarts: int
    agent: AgentCounts
    #: Behaviour rates of the frames of experience (:class:`~physlearn.envs.behaviour.BehaviourCounts`).
    behaviour: dict[str, float]
    #: Per completed agent phase of a cycle: its intrinsic reward's quarter means and probe returns.
    intrinsic_by_loop: list[dict[str, float]]
    #: A conditioned predictor's world identification (``identification_regret``, ``judgement_accuracy``, ...;
    #: :func:`~physlearn.training.world_identification.unit_summary`); empty where none was inferred.
    identification: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """The flat dict of every field (counters, progress and agent counts spread out), ``curve`` included."""
        return {
            "reason": self.reason,
            **self.measures,
            "curve": self.curve,
            **self.counters.to_dict(),
            **self.progress.to_dict(),
            "restarts": self.restarts,
            **asdict(self.agent),
            "behaviour": self.behaviour,
            "intrinsic_by_loop": self.intrinsic_by_loop,
            **self.identification,
        }
