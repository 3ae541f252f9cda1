"""The comparison report: table, verdict, plots, video link, notes and summary.json."""

from __future__ import annotations

import json

import numpy as np
import pytest

from physlearn.errors import InputError
from physlearn.evaluation.curves import Curve
from physlearn.evaluation.report import decision_header, table_header, write_report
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


def section(text: str, heading: str) -> str:
    """The body of the report's ``## heading`` section."""
    return text.split(f"\n## {heading}\n", 1)[1].split("\n## ", 1)[0]


def table_rows(body: str) -> list[list[str]]:
    """The cells of a markdown table's body rows in ``body``."""
    lines = [line for line in body.splitlines() if line.startswith("| ")][1:]
    return [[cell.strip() for cell in line.strip("|").split(" | ")] for line in lines]


def test_report_leads_with_the_figure_and_the_verdict_and_ends_with_the_config(report):
    _, text, _ = report
    headings = [line for line in text.splitlines() if line.startswith("## ")]
    assert headings[:3] == ["## Verdict", "## Results", "## Test loss in detail"]
    assert headings[-1] == "## What was run"
    assert text.index("](curves.png)") < text.index("## Verdict")  # the main figure comes first
    assert text.index("frames_budget: 10000") > text.index("## Notes")  # the config is last
    assert "no interval" not in text  # 3 worlds: every number has its interval


def test_the_decision_table_has_the_deciding_columns_in_method_order(report):
    out, text, _ = report
    results = section(text, "Results")
    assert "| " + " | ".join(decision_header()) + " |" in results
    rows = table_rows(results)
    # the method table's order: the dissertation's 5.1 and 5.2, then the baselines
    assert [row[0] for row in rows] == ["separate", "concurrent", "random", "passive"]
    summary = json.loads((out / "summary.json").read_text())
    separate = rows[0]
    assert separate[1] == "3"  # worlds: seeds are averaged within a world
    difference = summary["vs_random"]["separate"]["final_loss"]["difference"]
    assert separate[3].startswith(f"{difference['mean']:.4g} [") and separate[6] == "3/3 / 3/3"
    assert rows[2][3] == "(baseline)"


def test_the_detail_has_the_full_table_with_sign_tests(report):
    _, text, _ = report
    detail = section(text, "Test loss in detail")
    assert "| " + " | ".join(table_header()) + " |" in detail
    assert "frames to reach the halfway target" in detail and "epochs" not in text
    separate = table_rows(detail)[0]
    # 3/3 worlds lower on both measures; sign test p = 2 / 2**3 = 0.25, Holm over the 6 comparisons: 1.
    assert separate[-2] == "3/3 / 3/3 (0.25, 1; 0.25, 1)"
    assert separate[-1] == "n/a"  # no general arm in these curves


def test_report_states_verdicts_one_line_a_method_and_the_config(report):
    _, text, _ = report
    verdict = [line for line in section(text, "Verdict").splitlines() if line.startswith("- ")]
    assert [line.split(":")[0] for line in verdict] == ["- separate", "- concurrent", "- passive"]
    assert "the predictor learns faster with separate than with random (AUC interval excludes 0)" in verdict[0]
    assert "passive ends higher than random (final loss interval excludes 0)" in verdict[2]
    assert "frames_budget: 10000" in text
    assert '`[0, 3, 0, 3, -3, 0, "B"]`' in text
    assert "- seeds: 0, 1" in text


def test_one_world_says_once_that_there_is_no_interval(tmp_path):
    curves = [c for c in make_curves() if c.world == WORLDS[0] and c.seed == 0]
    text = write_report(tmp_path, curves, title="one world", config={}).read_text()
    assert text.count("no 95% interval or sign test can be given") == 1
    assert section(text, "Verdict").index("With 1 world") < section(text, "Verdict").index("- separate")
    assert "no interval" not in text and "n=1" not in text
    separate = table_rows(section(text, "Results"))[0]
    assert "[" not in separate[2] and separate[6] == "1/1 / 1/1"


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
