"""A finished stage made before a config key was added: reused where the new key is asked for as the code behaved
before it existed, refused for any other value, and refused for a key not known to behave as before."""

from __future__ import annotations

import json

import pytest

from physlearn.errors import InputError
from physlearn.experiments.stages import DONE_FILE, added_as_before, differing_keys, mark_stage_done, stage_done

NOW = {
    "agent": {"name": "x", "reward_baseline": ""},
    "experimenter": {"reward": {"kind": "id_progress", "baseline": "none"}},
}


def _before(identity: dict) -> dict:
    """``identity`` as a marker written before reward.baseline and agent.reward_baseline existed."""
    old = json.loads(json.dumps(identity))
    del old["agent"]["reward_baseline"], old["experimenter"]["reward"]["baseline"]
    return old


def test_an_added_key_asked_as_before_is_no_difference_and_any_other_value_is():
    assert differing_keys(_before(NOW), NOW) == []
    asked = json.loads(json.dumps(NOW))
    asked["experimenter"]["reward"]["baseline"] = "passive"
    assert differing_keys(_before(NOW), asked) == ["experimenter.reward.baseline"]
    # a key that exists in both is compared as ever, whatever its value
    made = json.loads(json.dumps(NOW))
    made["experimenter"]["reward"]["baseline"] = "passive"
    assert differing_keys(made, NOW) == ["experimenter.reward.baseline"]
    assert added_as_before("reward.baseline", "none") and not added_as_before("segments.contacts", True)
    assert added_as_before("learner.segments.perceivers", 1) and not added_as_before("perceivers", 8)
    assert not added_as_before("other.baseline", "none")  # matched on whole dotted parts, not any suffix
    assert added_as_before("question_frame", "none") and added_as_before("experimenter.question_frame", "none")
    assert added_as_before("agent.question_frame", "") and not added_as_before("question_frame", "canonical")


def test_a_stage_made_before_the_key_resumes_and_a_key_not_listed_is_refused(tmp_path):
    mark_stage_done(tmp_path, {"record": 1}, _before(NOW))
    assert stage_done(tmp_path, NOW)["record"] == 1
    (tmp_path / DONE_FILE).unlink()
    made = {"learner": {"segments": {"sigma": 0.8}}}
    mark_stage_done(tmp_path, {"record": 2}, made)
    with pytest.raises(InputError, match=r"learner.segments.contacts \(was None, asked True\)"):
        stage_done(tmp_path, {"learner": {"segments": {"sigma": 0.8, "contacts": True}}})
