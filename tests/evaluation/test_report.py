"""The comparison report: table, verdict, plots, video link, notes and summary.json."""

from __future__ import annotations

import json

import numpy as np
import pytest

from physlearn.errors import InputError
from physlearn.evaluation.curves import Curve
from physlearn.evaluation.report import table_header, write_report
from physlearn.evaluation.statistics import summarise

WORLDS = ([0, 3, 0, 3, -3, 0, "B"], [0, 0, 0, 0, 0, 0, "same"], [3, -3, 0, 0, 3, 0, "A"])
FRAMES = [0, 2500, 5000, 7500, 10000]
RATES = {"separate": 2.0, "concurrent": 1.0, "random": 1.0, "passive": 0.6}


def make_curves(rates=RATES) -> list[Curve]:
    rng = np.random.default_rng(3)
    curves = []
    for world in WORLDS:
        for seed in (0, 1):
            for method, rate in rates.items():
                losses = 0.2 + 0.1 * np.exp(-rate * np.array(FRAMES) / 5000) + rng.normal(0, 0.001, len(FRAMES))
                curves.append(Curve(method, list(world), seed, FRAMES, losses.tolist()))
    return curves


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "report"
    curves = make_curves()
    path = write_report(
        out,
        curves,
        title="Active learning: separate vs random",
        config={"frames_budget": 10000, "seeds": (0, 1), "worlds": list(WORLDS)},
        notes=["synthetic curves for the test"],
        video=str(out / "episode.mp4"),
        extra_sections=[("Timings", "took 3 s")],
    )
    return out, path.read_text(), curves


def test_report_has_table_and_every_method_row(report):
    _, text, _ = report
    assert "| " + " | ".join(table_header()) + " |" in text
    assert "frames to reach the halfway target" in text and "epochs" not in text
    rows = [line for line in text.splitlines() if line.startswith("| ") and not line.startswith("| method")]
    # the method table's order: the dissertation's 5.1 and 5.2, then the baselines
    assert [row.split(" | ")[0][2:] for row in rows] == ["separate", "concurrent", "random", "passive"]
    separate = rows[0].split(" | ")
    assert separate[1] == "3"  # worlds: seeds are averaged within a world
    # 3/3 worlds lower on both measures; sign test p = 2 / 2**3 = 0.25, Holm over the 6 comparisons: 1.
    assert separate[-2] == "3/3 / 3/3 (0.25, 1; 0.25, 1)"
    assert separate[-1].rstrip(" |") == "n/a"  # no general arm in these curves


def test_report_states_verdicts_and_config(report):
    _, text, _ = report
    assert "## Verdict" in text
    assert "excludes 0: the predictor learns faster with separate than with random" in text
    assert "excludes 0: passive is worse than random" in text
    assert "frames_budget: 10000" in text
    assert '`[0, 3, 0, 3, -3, 0, "B"]`' in text
    assert "- seeds: 0, 1" in text


def test_report_embeds_existing_plots_and_links(report):
    out, text, _ = report
    for name in ("curves.png", "separate_vs_random.png", "concurrent.png", "per_world.png"):
        assert f"]({name})" in text
        assert (out / name).stat().st_size > 1000
    assert "[Episode video](episode.mp4)" in text
    assert "## Timings\n\ntook 3 s" in text
    assert "- synthetic curves for the test" in text


def test_summary_json_round_trips(report):
    out, _, curves = report
    saved = json.loads((out / "summary.json").read_text())
    # The report adds the measures (none in these curves) and the oracle rows (none) to summarise's numbers.
    assert saved.pop("measures") == {} and saved.pop("oracle") == []
    assert saved.pop("holm")["scope"] == "every table of this report"
    assert saved.pop("x_unit") == "frames"
    expected = summarise(curves)
    expected.pop("holm")
    assert saved == expected


def test_numbers_have_four_significant_digits(report):
    out, text, _ = report
    summary = json.loads((out / "summary.json").read_text())
    mean = summary["per_method"]["separate"]["final_loss"]["mean"]
    assert f"| separate | 3 | {mean:.4g} [" in text  # n counts worlds


def test_bad_curves_leave_an_earlier_report(tmp_path):
    (tmp_path / "report.md").write_text("earlier")
    duplicate = make_curves()[:1] * 2
    with pytest.raises(InputError, match="two curves"):
        write_report(tmp_path, duplicate, title="t", config={})
    assert [p.name for p in tmp_path.iterdir()] == ["report.md"]
    assert (tmp_path / "report.md").read_text() == "earlier"


def test_report_without_random_or_concurrent(tmp_path):
    curves = [c for c in make_curves() if c.method == "separate"]
    text = write_report(tmp_path, curves, title="Separate only", config={}).read_text()
    assert "no method can be compared with the random learner" in text
    assert "concurrent.png" not in text and "## Video" not in text and "## Notes" not in text
    assert "| separate | 3 |" in text and "| n/a | n/a | n/a |" in text


def test_a_report_over_epochs_names_epochs_not_frames(tmp_path):
    """Figure 6.3's protocol plots test loss against epochs: its tables, verdicts and axes must say so."""
    text = write_report(tmp_path, make_curves(), title="epochs", config={}, x_unit="epochs").read_text()
    assert "| " + " | ".join(table_header("epochs")) + " |" in text
    assert "epochs to reach the halfway target" in text and "epochs of continued training" in text
    assert "frames to reach" not in text and "frames of experience" not in text
    assert json.loads((tmp_path / "summary.json").read_text())["x_unit"] == "epochs"
