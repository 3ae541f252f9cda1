"""Trial specs replay in one batch; the port agrees with the reference Box2D trajectories."""

from __future__ import annotations

import json
import statistics

import numpy as np
import pytest

from physlearn.errors import InputError
from physlearn.paths import BOX2D_DEV_TRIALS, BOX2D_TRAJECTORIES
from physlearn.world.fidelity import agreement_horizon, compare_cases, load_reference_cases, summarize
from physlearn.world.trials import TrialSpec, parse_specs, replay

SPEC = {
    "setup": [3, 0, 0, 0, 0, -3, "B"],
    "start": {"pos": [[1, 1], [2, 2], [3, 3], [4, 1]], "vel": [[1, 0], [0, 1], [-1, 0], [0, -1]]},
    "actions": [1, 1, 3, 5, 0],
}

#: The port's median agreement with the 15 public cases is all their 605 frames (52 with Chipmunk's contact solve).
MEDIAN_HORIZON_FLOOR = 400
#: On the 60 development cases (their first 300 frames) the port agrees over all 300 frames in 59 cases, every
#: kind's median 300, where the reference agrees with itself (1e-4 m perturbation) for a median of 116; issue 24
#: asked for 70 overall and 60 passive, and the port with Chipmunk's contact solve gave 49 and 44. The floors
#: leave room for platform rounding (the port and Box2DWeb part only by rounding, which chaos grows).
DEV_MEDIAN_FLOOR = 250
DEV_PASSIVE_FLOOR = 250


def test_replay_length_and_batched_specs_match_single_replays():
    specs, single = parse_specs([SPEC, {**SPEC, "actions": [2] * 9}])
    assert not single
    frames = replay(specs)
    assert [f.shape for f in frames] == [(5 + 5 * 5, 22), (5 + 5 * 9, 22)]
    np.testing.assert_array_equal(frames[0], replay([specs[0]])[0])


def test_bad_action_is_named():
    with pytest.raises(InputError) as err:
        TrialSpec.parse({**SPEC, "actions": [0, 6]})
    assert err.value.field == "actions[1]"


def test_agreement_horizon_counts_frames_within_tolerance():
    reference = np.zeros((10, 22))
    frames = reference.copy()
    frames[6:, 6] = 0.051  # puck 1's x drifts 5.1 cm from frame 6
    assert agreement_horizon(frames, reference) == 6
    assert agreement_horizon(reference, reference) == 10


def test_port_agrees_with_box2d_reference():
    results = compare_cases(load_reference_cases(BOX2D_TRAJECTORIES))
    assert statistics.median(r.horizon for r in results) >= MEDIAN_HORIZON_FLOOR
    assert all(r.same_holds for r in results)
    # Grabs that happen within the agreement horizon grab the same puck on the same frame.
    for r in results:
        if r.reference_first_grab_frame is not None and r.reference_first_grab_frame < r.horizon:
            assert r.first_grab_frame == r.reference_first_grab_frame


def test_port_agrees_with_box2d_for_longer_than_box2d_with_itself_on_the_development_cases():
    results = compare_cases(load_reference_cases(BOX2D_DEV_TRIALS))
    summary = summarize(results)
    assert summary["all"]["cases"] == 60 and summary["all"]["cases_with_limit"] == 60
    assert summary["all"]["median_horizon"] >= DEV_MEDIAN_FLOOR
    assert summary["passive"]["median_horizon"] >= DEV_PASSIVE_FLOOR
    assert summary["all"]["ratio"] > 2.0  # over twice the reference's own chaos limit
    assert summary["same_holds"] == len(results)
    # Every grab the reference makes within the horizon is ours too, on the same frame.
    assert summary["grabs_within_horizon"] == summary["grab_cases"] >= 15
    assert summary["grab_cases_same_first_grab"] == summary["grab_cases"]


def test_the_limit_is_the_reference_against_its_perturbed_twin(tmp_path):
    case = {**SPEC, "kind": "passive"}
    frames = replay([TrialSpec.parse(case)])[0]
    twin = frames.copy()
    twin[12:, 6] += 0.06  # the twin's puck 1 is 6 cm off from frame 12
    cases = [
        {**case, "frames": frames.tolist(), "perturbed_frames": twin.tolist()},
        {**case, "frames": frames.tolist()},
    ]
    results = compare_cases(cases)
    assert [r.limit for r in results] == [12, None]
    assert [r.horizon for r in results] == [len(frames)] * 2
    summary = summarize(results)
    assert summary["all"]["median_limit"] == 12 and summary["all"]["cases_with_limit"] == 1
    assert summary["all"]["ratio"] == round(len(frames) / 12, 3)
    assert summary["random"]["cases"] == 0 and summary["random"]["median_horizon"] is None


def test_a_twin_of_another_length_and_a_damaged_xz_file_are_input_errors(tmp_path):
    bad = tmp_path / "cases.json"
    bad.write_text(json.dumps([{**SPEC, "frames": [[0.0] * 22] * 3, "perturbed_frames": [[0.0] * 22] * 2}]))
    with pytest.raises(InputError, match=r"case\[0\]\.perturbed_frames"):
        load_reference_cases(bad)
    damaged = tmp_path / "cases.json.xz"
    damaged.write_bytes(b"not xz at all")
    with pytest.raises(InputError, match="not xz-compressed"):
        load_reference_cases(damaged)
