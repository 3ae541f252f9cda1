"""argparse types for bounded numbers, so a command's range check is one line and its message one pattern.

A value outside the range, or not a number at all, raises :class:`argparse.ArgumentTypeError`: argparse turns it
into its one-line usage error naming the option, exit status 2.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable


def integer_in(low: int, high: int | None, bounds: str) -> Callable[[str], int]:
    """An integer in [low, high) (no upper bound when ``high`` is None); ``bounds`` says so in the message."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if value < low or (high is not None and value >= high):
            raise argparse.ArgumentTypeError(f"{text!r} must be {bounds}")
        return value

    return parse


def number_in(low: float, high: float, bounds: str, *, low_open: bool = False) -> Callable[[str], float]:
    """A finite number in [low, high], or (low, high] with ``low_open``; ``bounds`` says so in the message.

    NaN and the infinities are out of every range: a time or a rate of NaN would measure or play nothing.
    """

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
        above_low = value > low if low_open else value >= low
        if not (math.isfinite(value) and above_low and value <= high):
            raise argparse.ArgumentTypeError(f"{text!r} must be {bounds}")
        return value

    return parse


#: A random seed: numpy's seeds are 32-bit words, so one outside [0, 2**32) is refused rather than failing inside.
seed = integer_in(0, 2**32, "in [0, 2**32)")
