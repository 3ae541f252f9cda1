"""The CLI's bounded-number argparse types: the range's ends, open or closed, and what is not a number."""

from __future__ import annotations

import argparse
import re

import pytest

from physlearn.cli.numbers import integer_in, number_in


def test_integer_in_is_half_open_and_names_its_bounds():
    seed = integer_in(0, 4, "in [0, 4)")
    assert [seed(t) for t in ("0", "3")] == [0, 3]
    for text, message in (("4", "'4' must be in [0, 4)"), ("-1", "must be in [0, 4)"), ("1.5", "is not an integer")):
        with pytest.raises(argparse.ArgumentTypeError, match=re.escape(message)):
            seed(text)
    assert integer_in(1, None, "at least 1")("10000000000") == 10_000_000_000


@pytest.mark.parametrize("low_open", [False, True])
def test_number_in_closed_or_open_at_the_low_end(low_open):
    parse = number_in(1.0, 60.0, "in the range", low_open=low_open)
    assert parse("60") == 60.0 and parse("1.5") == 1.5
    if low_open:
        with pytest.raises(argparse.ArgumentTypeError, match="must be in the range"):
            parse("1")
    else:
        assert parse("1") == 1.0
    for text in ("60.001", "0.5", "nan", "inf", "-inf"):
        with pytest.raises(argparse.ArgumentTypeError, match="must be in the range"):
            parse(text)
    with pytest.raises(argparse.ArgumentTypeError, match="'fast' is not a number"):
        parse("fast")
