"""``physlearn bench segments``: the perceiving learner's rollout, setups last against batch first."""

from __future__ import annotations

import json

from physlearn.cli.main import main
from physlearn.models.world_latent import all_latents


def test_bench_segments_times_both_rollouts_and_a_trials_read(capsys):
    assert main(["bench", "segments", "--seconds", "0.2"]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    last = json.loads(out[-1])
    assert last["bench"] == "segments"
    setups = len(all_latents())
    for side in ("setups_last", "batch_first"):  # a step's milliseconds are the rate's inverse over all setups
        rate = last[f"{side}_steps_per_s"]
        assert (
            rate > 0
            and abs(last[f"ms_per_step_{side}"] - 1e3 * setups / rate) < 1e-3 + 1e-3 * last[f"ms_per_step_{side}"]
        )
    assert abs(last["ratio"] - last["setups_last_steps_per_s"] / last["batch_first_steps_per_s"]) < 0.01
    # the read scores frames of the 2,700 (contacts read: more than free motion alone would give) in some CPU time
    assert 0 < last["trial_frames_scored"] <= 2700 and last["trial_read_cpu_s"] > 0
