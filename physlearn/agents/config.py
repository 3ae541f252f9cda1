"""The RQN agent's configs: its network and learner, its exploration schedule, and how it trains from replay.

:class:`RQNTrainingConfig` is the part of a run's config that the RQN trainer
(:mod:`physlearn.agents.trainer`) reads: catch pre-training and the experimenter extend it, active learning holds one
as its ``rqn`` section with its own defaults. Where the learner computes (``device``) and its threads are the run's,
not the RQN's, so each run config declares them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from physlearn.config import option

#: Replay is allocated whole when a run starts, about 680 bytes an action (it stores the RQN's inputs, 5 x 34 float32;
#: a 1e11-action replay asked for 60 TiB): 10 million actions are about 6.8 GB, twenty times the defaults.
MAX_REPLAY_CAPACITY = 10_000_000


@dataclass
class AgentConfig:
    """The RQN and its DQN learner."""

    hidden: int = option(22, "LSTM hidden size of the RQN (the dissertation: 22)", min=1, max=1024)
    gamma: float = option(0.9, "discount (the dissertation: 0.9)", min=0.0, max=1.0)
    lr: float = option(1e-3, "Adam learning rate", min=0.0, max=1.0)
    batch_size: int = option(512, "learner minibatch size", min=1, max=65536)
    target_update_every: int = option(250, "learner updates between target-network copies", min=1)
    double: bool = option(True, "Double DQN targets (online argmax, target value)")
    huber: bool = option(True, "Huber TD loss instead of the dissertation's squared error")
    grad_clip: float = option(10.0, "gradient norm clip (0: none)", min=0.0)


@dataclass
class EpsilonConfig:
    """The dissertation's schedule (6.3) over finished episodes: 0.99, times 0.9995 every two episodes, floor 0.01.

    With many worlds at once an *episode* is one finished episode of any world, counted over all
    workers, so epsilon after ``n`` episodes is the value the dissertation's single world had after
    ``n``. Workers get epsilon from the driver with each chunk request.
    """

    start: float = option(0.99, "epsilon at the first episode", min=0.0, max=1.0)
    decay: float = option(0.9995, "factor applied every `every_episodes` finished episodes", min=0.0, max=1.0)
    every_episodes: int = option(2, "finished episodes (all worlds together) per decay step", min=1)
    floor: float = option(0.01, "lowest epsilon", min=0.0, max=1.0)

    def value(self, episodes: int) -> float:
        """Epsilon after ``episodes`` finished episodes."""
        return max(self.floor, self.start * self.decay ** (int(episodes) // self.every_episodes))

    def episodes_for(self, epsilon: float) -> int:
        """The fewest finished episodes after which the schedule is at or below ``epsilon`` (0 if it starts there)."""
        if self.decay >= 1 or epsilon >= self.start:
            return 0
        steps = int(math.ceil(math.log(max(epsilon, 1e-9) / self.start) / math.log(self.decay)))
        return steps * self.every_episodes


@dataclass
class RQNTrainingConfig:
    """How the RQN trains from replay while it plays (the fields the RQN trainer reads)."""

    agent: AgentConfig = option(AgentConfig(), "the RQN and its learner")
    epsilon: EpsilonConfig = option(EpsilonConfig(), "exploration schedule over finished episodes")
    replay_capacity: int = option(500_000, "replay size in actions", min=2, max=MAX_REPLAY_CAPACITY)
    learn_start: int = option(
        10_000, "transitions added to replay before the RQN trains", min=1, max=MAX_REPLAY_CAPACITY
    )
    replay_ratio: float = option(
        4.0,
        "sampled transitions the RQN trains on per action it learns from (all worlds; in the separate framework only "
        "its agent phases' actions)",
        min=0.0,
    )
    publish_every: int = option(20, "RQN updates between weight publishes", min=1)
