"""Calibration's per-trial files: the posterior's evidence at each checkpoint, the truth, and resuming."""

from __future__ import annotations

import numpy as np

from physlearn.observer.calibrate import TrialSet, accuracy, confidence_bins, load_set, run_set
from physlearn.observer.config import ObserverConfig
from physlearn.observer.hypotheses import full_space
from physlearn.observer.posterior import Posterior
from physlearn.observer.trials import make_trials

TINY = TrialSet("tiny", 2, 40, True, 5, (15, 40))


def test_a_set_is_scored_trial_by_trial_at_its_checkpoints_and_resumes(tmp_path):
    run_set(TINY, tmp_path, segment_frames=10, limit=1)
    assert [p.name for p in sorted(tmp_path.iterdir())] == ["tiny_0000.npz"]
    first = (tmp_path / "tiny_0000.npz").stat().st_mtime_ns
    run_set(TINY, tmp_path, segment_frames=10)
    assert (tmp_path / "tiny_0000.npz").stat().st_mtime_ns == first, "a trial on disk is not scored again"
    results = load_set(tmp_path, "tiny")
    frames, setups = make_trials(TINY.trials, TINY.frames, TINY.interactive, TINY.seed)
    space = full_space()
    assert len(results) == 2
    for k, result in enumerate(results):
        assert list(result["checkpoints"]) == [15, 40] and int(result["truth"]) == space.index(setups[k])
        np.testing.assert_array_equal(result["frames"], frames[k])
        posterior = Posterior(ObserverConfig(segment_frames=10, seed=TINY.seed * 100_000 + k), space)
        for c, (start, stop) in enumerate(((0, 15), (15, 40))):
            posterior.observe(frames[k, start:stop])
            np.testing.assert_array_equal(result["sq_error"][c], posterior.sq_error)
            np.testing.assert_array_equal(result["noise_dot"][c], posterior.noise_dot)
        assert (result["sq_error"][1] >= result["sq_error"][0]).all() and result["sq_error"][1].min() > 0
    assert accuracy(results, 0.5)["trials"] == 2


def test_every_question_falls_in_one_confidence_bin_even_a_float_sum_past_one():
    # a near-certain marginal's largest value can exceed 1 by an ulp or two; it was left out of every bin
    conf = np.array([1.0 / 3.0, 0.39, 0.4, 0.55, 0.99, 1.0, 1.0 + 3e-15])
    right = np.array([0.0, 1.0, 1.0, 0.0, 1.0, 1.0, 1.0])
    rows = confidence_bins(conf, right, conf)
    assert sum(row["questions"] for row in rows) == len(conf)
    by_bin = {row["confidence"]: row["questions"] for row in rows}
    assert by_bin == {"0.33-0.40": 2, "0.40-0.50": 1, "0.50-0.70": 1, "0.99-1.00": 3}
    assert rows[0]["map_right"] == 0.5
