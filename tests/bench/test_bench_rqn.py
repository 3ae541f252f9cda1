"""``physlearn bench rqn``: the RQN's sample-and-update speed at the unit's batch size against batch 1."""

from __future__ import annotations

import json

from physlearn.bench import rqn
from physlearn.cli.main import main


def test_the_replay_holds_the_transitions_it_was_filled_with():
    replay = rqn.filled_replay(seed=0)
    assert len(replay) == rqn.REPLAY_ACTIONS // rqn.WORLDS * rqn.WORLDS
    assert replay.sample(8).states.shape == (8, 5, 22)


def test_bench_rqn_measures_the_configs_agent_and_batch_one(capsys):
    code = main(
        ["bench", "rqn", "--seconds", "0.3", "--set", "active.agent.batch_size=16", "--set", "active.agent.hidden=4"]
    )
    assert code == 0
    out = capsys.readouterr().out.strip().splitlines()
    last = json.loads(out[-1])
    assert last["bench"] == "rqn" and last["batch"] == 16 and last["hidden"] == 4
    assert last["updates_per_s"] > 0 and last["batch1_updates_per_s"] > 0
    # an update's time is its sample's and its learner step's
    assert abs(last["ms_per_update"] - last["sample_ms"] - last["update_ms"]) < 0.01
    assert last["ratio"] > 0
