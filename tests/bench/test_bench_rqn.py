"""``physlearn bench rqn``: the RQN's sample-and-update speed at the unit's batch size against batch 1."""

from __future__ import annotations

import json

from physlearn.agents.rqn import RQN_INPUT_SIZE, RQNInputs
from physlearn.bench import rqn
from physlearn.bench.gemm import flops, rqn_update_gemms
from physlearn.cli.main import main


def test_the_replay_holds_the_transitions_it_was_filled_with():
    replay = rqn.filled_replay(seed=0)
    assert len(replay) == rqn.REPLAY_ACTIONS // rqn.WORLDS * rqn.WORLDS
    assert replay.sample(8).states.shape == (8, 5, 22)
    assert rqn.filled_replay(seed=0, encoding=RQNInputs()).sample(8).states.shape == (8, 5, RQN_INPUT_SIZE)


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
    # efficiency: the update's counted FLOPs per second over the same products' as plain GEMMs
    assert last["efficiency"] > 0 and last["frames_replay_efficiency"] > 0
    assert last["mflop_per_update"] == round(flops(rqn_update_gemms(16, 4)) / 1e6, 2)
    assert abs(last["efficiency"] - last["update_gflop_per_s"] / last["gemm_gflop_per_s"]) < 0.05 * last["efficiency"]
    assert abs(last["encoding_speedup"] - last["updates_per_s"] / last["frames_replay_updates_per_s"]) < 0.01
