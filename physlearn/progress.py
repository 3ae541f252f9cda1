"""A progress bar that long jobs update from their trainers' callbacks, and that is nothing when off."""

from __future__ import annotations

from typing import Any


class ProgressBar:
    """tqdm over ``total`` when ``enabled``; ``show(n, **postfix)`` moves it, ``close()`` ends it."""

    def __init__(self, total: float, desc: str, unit: str, enabled: bool = True, unit_scale: bool = False):
        self._bar = None
        if enabled:
            from tqdm import tqdm

            self._bar = tqdm(total=total, desc=desc, unit=unit, unit_scale=unit_scale)

    def show(self, n: float, **postfix: Any) -> None:
        if self._bar is None:
            return
        self._bar.n = min(n, self._bar.total)
        self._bar.set_postfix(refresh=False, **postfix)
        self._bar.refresh()

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
