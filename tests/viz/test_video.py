"""Video files: frame counts at a given fps, both formats, and atomic replacement."""

from __future__ import annotations

import imageio.v3 as iio
import numpy as np
import pytest

from physlearn.viz.video import frame_stride, write_video
from physlearn.world.setups import WorldSetup
from physlearn.world.start_states import sample_start
from physlearn.world.trials import TrialSpec, replay


@pytest.fixture(scope="module")
def frames() -> np.ndarray:
    spec = TrialSpec(WorldSetup((0.0,) * 6, "same"), sample_start(np.random.default_rng(0)), np.array([1, 1, 3, 5]))
    return replay([spec])[0]


def test_stride_keeps_real_time():
    assert [frame_stride(fps) for fps in (60, 30, 20, 12)] == [1, 2, 3, 5]


@pytest.mark.parametrize("suffix", [".mp4", ".gif"])
def test_writes_readable_video(tmp_path, frames, suffix):
    path = write_video(tmp_path / f"episode{suffix}", frames, fps=30)
    images = iio.imread(path)
    # 25 frames at stride 2: frames 0, 2, ..., 24.
    assert images.shape == (13, 400, 600, 3)
    assert list(tmp_path.iterdir()) == [path]


def test_failure_keeps_the_existing_file(tmp_path, frames):
    path = tmp_path / "episode.gif"
    path.write_bytes(b"precious")
    with pytest.raises(ValueError):
        write_video(path, frames[:, :-1], fps=30)
    assert path.read_bytes() == b"precious"
    assert list(tmp_path.iterdir()) == [path]


def test_unknown_suffix(tmp_path, frames):
    with pytest.raises(ValueError, match="mp4"):
        write_video(tmp_path / "episode.avi", frames)
