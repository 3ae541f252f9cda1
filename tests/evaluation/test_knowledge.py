"""The report's knowledge and strategies: the loss's statistics on the observer's columns, pooled strategy tallies."""

from __future__ import annotations

import json

import pytest

from physlearn.errors import InputError
from physlearn.evaluation.curves import Curve
from physlearn.evaluation.knowledge import knowledge_summary, strategies_summary
from physlearn.evaluation.report import write_report
from physlearn.observer.strategies import CODES

WORLD = [0, 3, 0, 3, -3, 0, "B"]


def _tally(periods: int, code: str, trials: int = 2) -> dict:
    share = {c: (1.0 if c == code and periods else 0.0) for c in CODES}
    return {"trials": trials, "control_periods": periods, "per_trial": periods / trials, "share": share}


def _curve(method: str, seed: int, force: float, periods: int = 0, world: list | None = None) -> Curve:
    return Curve(
        method,
        world or WORLD,
        seed,
        [0, 100, 200],
        [1.0, 0.9, 0.8],
        entropy=[8.2, 7.0, 6.0 - force],
        p_true=[0.0003, 0.001, 0.002],
        force_accuracy=[0.0, force / 2, force],
        mass_accuracy=[0.0, 0.5, 1.0],
        strategies=_tally(periods, "throwing"),
    )


WORLDS = [[0, 3, 0, 3, -3, 0, "B"], [0, 0, 0, 0, 0, 0, "same"], [3, 0, 0, 0, 0, -3, "A"]]


def test_knowledge_columns_get_the_loss_statistics_and_strategies_pool_over_units(tmp_path):
    curves = [_curve("infogain", s, 0.5 + 0.1 * s, periods=3, world=WORLDS[s]) for s in range(3)]
    curves += [_curve("random", s, 0.3 + 0.05 * s, periods=1, world=WORLDS[s]) for s in range(3)]
    summary = knowledge_summary(curves)
    force = summary["knowledge"]["force_accuracy"]
    assert force["infogain"]["final"]["mean"] == pytest.approx(0.6) and force["infogain"]["final"]["ci"] is not None
    assert force["infogain"]["vs_random"]["difference"]["mean"] == pytest.approx(0.6 - 0.35)
    assert force["infogain"]["vs_random"]["wins"] == 3  # higher accuracy is a win
    entropy = summary["knowledge"]["entropy"]["infogain"]["vs_random"]
    assert entropy["difference"]["mean"] < 0 and entropy["wins"] == 3  # lower entropy is a win
    assert "vs_random" not in force["random"]
    pooled = summary["strategies"]["infogain"]
    assert pooled["control_periods"] == 9 and pooled["trials"] == 6 and pooled["per_trial"] == pytest.approx(1.5)
    assert pooled["share"]["throwing"] == 1.0
    report = write_report(tmp_path, curves, title="t", config={}).read_text()
    assert "## Knowledge" in report and "(knowledge.png)" in report and (tmp_path / "knowledge.png").exists()
    assert "| infogain | 9 | 1.5 |" in report and "| people, mass question | 1413 | 3.92 |" in report
    written = json.loads((tmp_path / "summary.json").read_text())
    assert written["knowledge"]["entropy"]["random"]["final"]["n"] == 3  # worlds
    assert "holm_p" in written["knowledge"]["force_accuracy"]["infogain"]["vs_random"]  # in the report's Holm family
    assert "more in 3/3" in report


def test_seeds_of_one_world_are_averaged_before_the_interval():
    """The world is the unit of independence for the observer's columns too: three seeds of one world are n = 1."""
    curves = [_curve(m, s, 0.5 + 0.1 * s) for m in ("infogain", "random") for s in range(3)]
    force = knowledge_summary(curves)["knowledge"]["force_accuracy"]["infogain"]["final"]
    assert force["n"] == 1 and force["ci"] is None and force["mean"] == pytest.approx(0.6)


def test_curves_without_the_columns_add_nothing():
    plain = [Curve("random", WORLD, 0, [0, 10], [1.0, 0.9])]
    assert knowledge_summary(plain) == {} and strategies_summary(plain) == {}


def test_a_knowledge_column_of_the_wrong_length_is_named():
    with pytest.raises(InputError, match="entropy"):
        Curve("random", WORLD, 0, [0, 10], [1.0, 0.9], entropy=[8.2])
