"""The seed's epsilon schedule (dissertation 6.3): 0.99, times 0.9995 after every two episodes, floor 0.01.

With many worlds running at once an *episode* is one finished episode of any world (a catch or
500 actions), counted over all workers: epsilon after ``n`` finished episodes is
``max(floor, start * decay ** (n // every_episodes))``, the same value the seed's single world
would have after ``n`` episodes. Workers get epsilon from the driver with each chunk, so a
chunk's actions all use the value current when it was asked for.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class EpsilonSchedule:
    start: float = 0.99
    decay: float = 0.9995
    every_episodes: int = 2
    floor: float = 0.01

    def value(self, episodes: int) -> float:
        """Epsilon after ``episodes`` finished episodes."""
        return max(self.floor, self.start * self.decay ** (int(episodes) // self.every_episodes))
