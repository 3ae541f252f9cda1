"""Statistics of learning curves: per-curve measures, intervals and the paired comparison against random."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from physlearn.errors import InputError
from physlearn.evaluation.curves import Curve
from physlearn.evaluation.statistics import (
    apply_holm,
    auc,
    common_grid,
    frames_to_reach,
    holm,
    mean_interval,
    reach_target,
    sign_test,
    summarise,
    t_quantile_975,
)
from physlearn.evaluation.verdicts import verdict_lines

WORLDS = ([0, 3, 0, 3, -3, 0, "B"], [0, 0, 0, 0, 0, 0, "same"], [3, -3, 0, 0, 3, 0, "A"])
FRAMES = [0, 100, 200, 300, 400]


def curve(losses, frames=FRAMES, method="separate", world=WORLDS[0], seed=0) -> Curve:
    return Curve(method, list(world), seed, list(frames), [float(v) for v in losses])


def comparison(offsets: dict[str, list[float]], noise: float = 0.0) -> list[Curve]:
    """One curve per method and unit; method loss = random's + that unit's offset."""
    rng = np.random.default_rng(1)
    curves = []
    units = [(w, s) for w in WORLDS for s in (0, 1)]
    for k, (world, seed) in enumerate(units):
        base = 0.3 + 0.05 * k - 0.0002 * np.array(FRAMES) + rng.normal(0, noise, len(FRAMES))
        curves.append(curve(base, method="random", world=world, seed=seed))
        for method, unit_offsets in offsets.items():
            curves.append(curve(base + unit_offsets[k], method=method, world=world, seed=seed))
    return curves


# --- per-curve measures -----------------------------------------------------------------------


def test_auc_of_constant_curve_is_the_constant():
    assert auc(curve([0.37] * 5)) == pytest.approx(0.37)


def test_auc_of_linear_decay_is_its_midpoint_value():
    # 1.0 at frame 0 down to 0.2 at frame 400: the mean over the span is 0.6.
    assert auc(curve(np.linspace(1.0, 0.2, 5))) == pytest.approx(0.6)


def test_auc_weights_by_frame_spacing():
    # Falls linearly 1 -> 0 over [0, 100], then stays 0 to 400: area 50 over a span of 400.
    c = curve([1.0, 0.0, 0.0], frames=[0, 100, 400])
    assert auc(c) == pytest.approx(50 / 400)


def test_common_grid_truncates_to_shared_span_and_keeps_all_points():
    long = curve([1, 1, 1, 1, 1], frames=[0, 100, 200, 300, 400])
    short = curve([1, 1, 1], frames=[0, 150, 300], method="random")
    assert common_grid([long, short]).tolist() == [0, 100, 150, 200, 300]
    # On the common grid the long curve is only averaged up to frame 300.
    ramp = curve([0, 1, 2, 3, 4], frames=[0, 100, 200, 300, 400])
    assert auc(ramp, common_grid([ramp, short])) == pytest.approx(1.5)


def test_different_grids_are_warned_about():
    summary = summarise([curve([1, 0.5, 0.4, 0.3, 0.2], method="random"), curve([1, 0.5, 0.2], frames=[0, 150, 300])])
    assert summary["frames"] == [0.0, 300.0]
    assert any("common grid over frames 0-300" in w for w in summary["warnings"])
    assert any("end at different frames" in w for w in summary["warnings"])


def test_disjoint_frame_ranges_are_an_error():
    with pytest.raises(InputError, match="do not overlap"):
        common_grid([curve([1, 1], frames=[0, 10]), curve([1, 1], frames=[20, 30])])


def test_frames_to_reach_interpolates_between_evaluations():
    c = curve([1.0, 1.0, 0.5, 0.4, 0.3])
    assert frames_to_reach(c, 0.75) == pytest.approx(150.0)
    assert frames_to_reach(c, 0.5) == pytest.approx(200.0)
    assert frames_to_reach(c, 2.0) == 0.0


def test_frames_to_reach_takes_the_first_crossing():
    c = curve([1.0, 0.4, 0.9, 0.3, 0.2])
    assert frames_to_reach(c, 0.7) == pytest.approx(50.0)


def test_never_reached_is_none_and_counted():
    # The target is halfway from the common start (1.0) to the best final loss (random's 0.6): 0.8.
    curves = [curve([1.0, 0.9, 0.8, 0.7, 0.6], method="random"), curve([1.0, 0.98, 0.97, 0.96, 0.95])]
    assert frames_to_reach(curves[1], 0.6) is None
    reach = summarise(curves)["per_method"]["separate"]["frames_to_reach"]
    assert reach == {"n": 1, "reached": 0, "median": None}


def test_reach_target_is_halfway_to_the_best_final_loss_and_favours_no_method():
    random = curve([1.0, 0.9, 0.8, 0.7, 0.6], method="random")
    better = curve([1.0, 0.7, 0.5, 0.4, 0.2])
    assert reach_target([random, better]) == pytest.approx(0.6)
    summary = summarise([random, better])
    by_method = {row["method"]: row["frames_to_reach"] for row in summary["per_unit"]}
    # Random reaches 0.6 only at its last point; the better method half way between 100 and 200.
    assert by_method == {"random": pytest.approx(400.0), "separate": pytest.approx(150.0)}
    # When nobody ended below the start there is no target.
    assert reach_target([curve([1.0] * 5), curve([1.0, 1.1, 1.2, 1.1, 1.05], method="random")]) is None


# --- intervals --------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "df, expected",
    [
        (1, 12.706),
        (2, 4.303),
        (9, 2.262),
        (19, 2.093),
        (30, 2.042),
        (40, 2.021),
        (60, 2.000),
        (120, 1.980),
        (10**6, 1.960),
    ],
)
def test_t_quantile_matches_tables(df, expected):
    assert t_quantile_975(df) == pytest.approx(expected, abs=1e-3)


def test_t_expansion_joins_the_table_smoothly():
    assert t_quantile_975(30) > t_quantile_975(31) > t_quantile_975(32)


def test_t_interval_by_hand():
    values = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0]
    stats = mean_interval(values)
    sd = math.sqrt(sum((v - 5.5) ** 2 for v in values) / 9)  # 3.02765
    half = 2.2622 * sd / math.sqrt(10)  # 2.16585
    assert stats["mean"] == pytest.approx(5.5)
    assert stats["ci"] == pytest.approx([5.5 - half, 5.5 + half])
    assert stats["ci"][0] == pytest.approx(3.334, abs=1e-3)


def test_interval_needs_two_units():
    assert mean_interval([0.3])["ci"] is None
    assert mean_interval([])["mean"] is None


# --- paired comparison ---------------------------------------------------------


def test_method_better_in_every_unit_wins_everywhere_with_ci_below_zero():
    offsets = [-0.01, -0.02, -0.015, -0.03, -0.012, -0.025]
    summary = summarise(comparison({"separate": offsets}, noise=0.01))
    versus = summary["vs_random"]["separate"]
    assert versus["n"] == 3  # worlds: the two seeds of each world are averaged first
    for measure in ("final_loss", "auc"):
        assert versus[measure]["wins"] == 3 and versus[measure]["losses"] == 0
        assert versus[measure]["sign_p"] == pytest.approx(0.25)
        assert versus[measure]["difference"]["mean"] == pytest.approx(np.mean(offsets))
        assert versus[measure]["difference"]["ci"][1] < 0
    lines = verdict_lines(summary)
    assert any("learns faster with separate than with random (AUC interval excludes 0)" in line for line in lines)
    assert not any("includes 0" in line for line in lines)
    assert summary["per_method"]["separate"]["frames_to_reach"]["reached"] == 3


def test_worse_method_is_called_worse():
    summary = summarise(comparison({"passive": [0.02, 0.03, 0.025, 0.02, 0.04, 0.03]}))
    assert summary["vs_random"]["passive"]["final_loss"]["wins"] == 0
    lines = verdict_lines(summary)
    assert any("passive ends higher than random (final loss interval excludes 0)" in line for line in lines)


def test_mixed_differences_include_zero():
    # Per world (seeds averaged): +0.011, -0.011, +0.004.
    summary = summarise(comparison({"concurrent": [0.01, 0.012, -0.01, -0.012, 0.005, 0.003]}))
    versus = summary["vs_random"]["concurrent"]["final_loss"]
    assert versus["wins"] == 1 and versus["losses"] == 2
    lines = [line for line in verdict_lines(summary) if line.startswith("concurrent: final loss")]
    assert len(lines) == 1
    assert "final loss: no evidence of a difference from random (interval includes 0)" in lines[0]
    assert "lower in 1/3 worlds (sign test p=1" in lines[0]


def test_ties_are_not_wins():
    # Per world (seeds averaged): 0, -0.005, +0.005.
    summary = summarise(comparison({"passive": [0.0, 0.0, -0.01, 0.0, 0.01, 0.0]}))
    versus = summary["vs_random"]["passive"]["final_loss"]
    assert (versus["wins"], versus["ties"], versus["losses"]) == (1, 1, 1)


def test_seeds_are_averaged_within_a_world_before_intervals():
    # World 0: the seeds disagree (-0.03, +0.01: mean -0.01); worlds 1 and 2 are lower in both seeds.
    summary = summarise(comparison({"separate": [-0.03, 0.01, -0.02, -0.02, -0.01, -0.03]}))
    versus = summary["vs_random"]["separate"]["final_loss"]
    assert versus["difference"]["n"] == 3 and versus["wins"] == 3
    assert versus["difference"]["mean"] == pytest.approx(np.mean([-0.01, -0.02, -0.02]))
    by_hand = mean_interval([-0.01, -0.02, -0.02])
    assert versus["difference"]["ci"] == pytest.approx(by_hand["ci"])
    world0 = [r for r in summary["per_world"] if r["method"] == "separate" and r["world"] == WORLDS[0]]
    assert len(world0) == 1 and world0[0]["seeds"] == 2
    assert summary["per_method"]["separate"]["n"] == 3 and summary["per_method"]["separate"]["units"] == 6


# --- sign test and Holm ------------------------------------------------------------------------


@pytest.mark.parametrize(
    "wins, losses, expected",
    [
        (6, 0, 2 / 64),  # 2 * 0.5**6
        (0, 6, 2 / 64),
        (14, 6, 0.11532),  # the "14/20 lower": 2 * P(X <= 6), X ~ Bin(20, 1/2)
        (10, 10, 1.0),
        (0, 0, 1.0),
        (9, 1, 22 / 1024),  # 2 * (1 + 10) / 2**10
    ],
)
def test_sign_test_is_the_exact_two_sided_binomial(wins, losses, expected):
    assert sign_test(wins, losses) == pytest.approx(expected, abs=1e-5)


def test_holm_adjusts_in_step_down_order():
    # Sorted: 0.005 x 4 = 0.02, 0.01 x 3 = 0.03, 0.03 x 2 = 0.06, 0.04 x 1 = 0.04 -> kept monotone: 0.06.
    assert holm([0.01, 0.04, 0.03, 0.005]) == pytest.approx([0.03, 0.06, 0.06, 0.02])
    assert holm([0.5, 0.9]) == pytest.approx([1.0, 1.0])  # 0.5 x 2 = 1, and 0.9 is raised to it
    assert holm([]) == []


def test_holm_family_covers_every_comparison_of_every_summary():
    one = summarise(comparison({"separate": [-0.01] * 6, "passive": [0.02] * 6}))
    two = summarise(comparison({"separate": [-0.02] * 6}))
    assert one["holm"]["family"] == 4  # 2 methods x (final loss, AUC)
    assert apply_holm([one, two], "test") == 6
    record = one["vs_random"]["separate"]["final_loss"]
    assert record["holm_p"] == pytest.approx(min(1.0, 6 * record["sign_p"]))  # all six p-values are 0.25
    assert one["holm"] == two["holm"] == {"family": 6, "scope": "test", "level": 0.05}


def test_general_arm_gives_a_gain_beyond_generic_learning():
    summary = summarise(comparison({"separate": [-0.03] * 6, "general": [-0.01] * 6}))
    versus = summary["vs_general"]["separate"]["final_loss"]
    assert versus["difference"]["mean"] == pytest.approx(-0.02)
    assert summary["vs_general"]["random"]["final_loss"]["difference"]["mean"] == pytest.approx(0.01)
    assert "general" not in summary["vs_general"]
    assert any("gain beyond generic learning" in line for line in verdict_lines(summary))


def test_summary_is_json_and_reports_units():
    summary = summarise(comparison({"separate": [-0.01] * 6}))
    assert json.loads(json.dumps(summary)) == summary
    assert summary["n_units"] == 6 and summary["seeds"] == [0, 1]
    assert summary["methods"] == ["separate", "random"]
    assert len(summary["per_unit"]) == 12


def test_missing_random_is_reported_not_crashed():
    summary = summarise([curve([0.3, 0.2, 0.1, 0.1, 0.1])])
    assert summary["vs_random"] == {}
    assert "no method can be compared" in verdict_lines(summary)[0]
    assert any('no "random" curves' in w for w in summary["warnings"])


def test_duplicate_curve_for_a_unit_is_an_error():
    with pytest.raises(InputError, match="two curves"):
        summarise([curve([1] * 5), curve([2] * 5)])
