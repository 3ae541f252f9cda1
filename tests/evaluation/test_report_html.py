"""The report as one self-contained HTML page, opened in a headless Chromium: the page loads, every image decodes
(naturalWidth > 0) and the embedded episode video has a decoded frame (readyState >= HAVE_CURRENT_DATA), with the
report's files moved away so nothing can come from beside the page.

Chromium is Debian's (``apt-get install chromium``; .ci/run installs it when missing). The page is probed by a
script appended to a copy of it, which writes what the browser saw into the DOM that ``--dump-dom`` prints after
the virtual time budget (enough for the load and the video's first frame).
"""

from __future__ import annotations

import html
import json
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from test_report import make_curves

from physlearn.evaluation.html import render_html
from physlearn.evaluation.report import write_report
from physlearn.viz.video import write_video
from physlearn.world.setups import WorldSetup
from physlearn.world.start_states import sample_start
from physlearn.world.trials import TrialSpec, replay

BROWSER = next((p for p in map(shutil.which, ("chromium", "chromium-browser", "google-chrome")) if p), None)
#: What the browser saw: each image's (complete, naturalWidth), each video's (readyState, videoWidth, error code).
PROBE = """<script>
window.addEventListener("load", () => {
  const videos = [...document.querySelectorAll("video")];
  const report = () => {
    const out = document.createElement("pre");
    out.id = "probe";
    out.textContent = JSON.stringify({
      images: [...document.images].map((i) => [i.complete, i.naturalWidth]),
      videos: videos.map((v) => [v.readyState, v.videoWidth, v.error ? v.error.code : 0]),
    });
    document.body.appendChild(out);
  };
  const settled = (v) => v.readyState >= 2 || v.error;
  const wait = () => (videos.every(settled) ? report() : setTimeout(wait, 50));
  wait();
});
</script>"""
HAVE_CURRENT_DATA = 2


@pytest.fixture(scope="module")
def page(tmp_path_factory) -> tuple[Path, str]:
    """A small report with its video, written as HTML, then alone in a folder of its own."""
    out = tmp_path_factory.mktemp("run")
    spec = TrialSpec(WorldSetup((0.0,) * 6, "same"), sample_start(np.random.default_rng(0)), np.array([1, 1, 3, 5]))
    write_video(out / "episode.mp4", replay([spec])[0], fps=30)
    curves = [c for c in make_curves() if c.seed == 0]
    write_report(out, curves, title="HTML report", config={"frames": 10000}, video=str(out / "episode.mp4"))
    alone = tmp_path_factory.mktemp("alone") / "report.html"
    shutil.copy(out / "report.html", alone)
    return alone, alone.read_text()


def test_the_page_has_every_figure_and_the_video_inline_and_links_nothing_outside(page):
    _, text = page
    images = re.findall(r'<img\b[^>]*\bsrc="([^"]*)"', text)
    assert len(images) == 4  # curves, concurrent vs random, per world, and nothing else in these curves
    assert all(src.startswith("data:image/png;base64,") for src in images)
    assert re.findall(r'<video\b[^>]*\bsrc="(data:video/mp4;base64,)', text) == ["data:video/mp4;base64,"]
    outside = [
        ref
        for ref in re.findall(r'\b(?:src|href)="([^"]*)"', text)
        if not ref.startswith(("data:", "#", "http://", "https://"))
    ]
    assert outside == []
    assert "<table>" in text and "<h2>Verdict</h2>" in text


def test_the_page_loads_in_a_headless_browser_with_its_images_and_video_decoded(page, tmp_path):
    assert BROWSER, "headless Chromium is needed: apt-get install -y chromium (.ci/run does it)"
    path, text = page
    probed = tmp_path / "probed.html"
    probed.write_text(text.replace("</body>", PROBE + "\n</body>"))
    dom = subprocess.run(
        [BROWSER, "--headless", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--mute-audio"]
        + ["--virtual-time-budget=15000", "--dump-dom", probed.as_uri()],
        capture_output=True,
        text=True,
        timeout=120,
    ).stdout
    found = re.search(r'<pre id="probe">(.*?)</pre>', dom, re.DOTALL)
    assert found, f"the page's probe never ran: {dom[-500:]!r}"
    seen = json.loads(html.unescape(found.group(1)))
    assert len(seen["images"]) == 4 and all(complete and width > 0 for complete, width in seen["images"])
    [(ready, width, error)] = seen["videos"]
    assert error == 0 and ready >= HAVE_CURRENT_DATA and width > 0


def test_a_missing_file_stays_a_link_and_markup_is_rendered(tmp_path):
    (tmp_path / "a.png").write_bytes(b"\x89PNG not really")
    text = render_html("# T\n\n![shown](a.png)\n\n![gone](b.png)\n\n| a | b |\n|---|---|\n| 1 | 2 |\n", "T", tmp_path)
    assert 'src="data:image/png;base64,' in text and 'src="b.png"' in text
    assert "<td>1</td>" in text and "<title>T</title>" in text
