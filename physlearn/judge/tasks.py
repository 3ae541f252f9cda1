"""Where the judgement run's independent stages run: ``parallel`` Ray tasks at once, or one by one in this process.

The training, play and read stages are independent across agents, seeds and worlds. With ``parallel: 1`` each runs
in this process, and the stop flag is checked before each; otherwise as Ray tasks of a local runtime
(:func:`~physlearn.ray_session.init_ray`, ``parallel`` CPUs), at most ``parallel`` in flight
(:func:`~physlearn.ray_session.bounded_map`), and a stop lets those running finish, starts no more, and stops the job
once their results are in. The same function runs either way, so the two give the same records. Results come back
in the order they finish; the caller files each (its marker) as it comes.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from typing import Any, TypeVar

from physlearn.experiments.stages import check_stop

T = TypeVar("T")


def map_stage(
    fn: Callable[[T], Any],
    items: Sequence[T],
    parallel: int,
    stop: Any,
    describe: Callable[[T], str],
) -> Iterator[Any]:
    """``fn(item)`` for every item (module doc); ``describe(item)`` names it in the stopped line."""
    if not items:
        return
    if parallel <= 1:
        for item in items:
            check_stop(stop, describe(item))
            yield fn(item)
        return
    from physlearn.ray_session import map_tasks

    yield from map_tasks(fn, items, parallel, stop=lambda: bool(stop))
    check_stop(stop, describe(items[-1]))
