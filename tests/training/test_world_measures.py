"""Measures the hidden world moves: contact windows, velocity jumps, rollouts, the simulator oracle, the general arm."""

from __future__ import annotations

import json

import numpy as np
import torch
from _contact_windows import contact_windows as pressed_pairs

from physlearn.config import load_config
from physlearn.data.windows import INPUT_FRAMES
from physlearn.distributed.workers import RolloutWorker
from physlearn.models.baselines import infinite_inertia
from physlearn.runs import prepare_run
from physlearn.training.active import CURVE_FILE, ActiveConfig, ActiveTrainer
from physlearn.training.world_measures import (
    CONTACT_DISTANCE,
    SimulatorOracle,
    WorldMeasures,
    contact_windows,
    step_loss,
    velocity_jumps,
)
from physlearn.training.world_test_set import free_flight, world_test_set
from physlearn.world.layout import FRAME_SIZE, puck_view
from physlearn.world.setups import WorldSetup

WORLD = [0, 3, 0, 3, -3, 0, "B"]
APART = np.array([[1.0, 1.0], [5.0, 1.0], [1.0, 3.0], [5.0, 3.0]])


def _window(gap: float | None = None, jump: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """One window (1, 5, 22) + target (1, 16): pucks at rest far apart; puck 2 ``gap`` from puck 1 in the target's
    frame; puck 1's velocity jumping by ``jump`` m/s at the target."""
    frames = np.zeros((1, 6, FRAME_SIZE))
    pucks = puck_view(frames)
    pucks[..., :2] = APART
    if gap is not None:
        pucks[0, 5, 1, :2] = APART[0] + [gap, 0.0]
    pucks[0, 5, 0, 2] = jump
    return frames[:, :5], frames[:, 5, 6:]


def test_contact_is_two_centres_within_two_radii_and_a_centimetre_in_any_frame():
    assert contact_windows(*_window(gap=CONTACT_DISTANCE - 1e-3))[0]
    assert not contact_windows(*_window(gap=CONTACT_DISTANCE + 1e-3))[0]
    assert not contact_windows(*_window())[0]


def test_a_velocity_jump_takes_a_window_out_of_free_flight():
    assert not velocity_jumps(*_window(jump=0.4))[0] and velocity_jumps(*_window(jump=0.6))[0]
    assert free_flight(*_window(jump=0.4))[0] and not free_flight(*_window(jump=0.6))[0]


def test_the_oracle_knows_the_world_and_a_wrong_setup_does_not(tmp_path):
    samples, index, free = world_test_set(WORLD, 1, 2000, 0, tmp_path / "test")
    weights = torch.full((4,), 0.25)
    measures = WorldMeasures(WORLD, samples, index, free, weights, rollouts=16)
    assert 0 < len(measures.contact_index) < len(index)
    oracle = measures.oracle()
    inertia = step_loss(infinite_inertia, samples, index, weights)
    assert oracle["test_loss"] < inertia / 20
    assert oracle["test_windows"] == len(index) and oracle["contact_windows"] == len(measures.contact_index)
    wrong = step_loss(SimulatorOracle([3, 3, 3, 3, 3, 3, "same"], 256), samples, measures.contact_index, weights)
    assert oracle["contact_loss"] < wrong
    inertia_rollout = measures.rollout_error(infinite_inertia)
    assert set(oracle["rollout_error_m"]) == {"30", "60", "120"}
    assert oracle["rollout_error_m"]["30"] < inertia_rollout["30"]
    assert inertia_rollout["30"] < inertia_rollout["120"]


def test_the_oracle_answers_a_window_the_same_whatever_ran_before_it_in_its_slot():
    """Scored twice in a row, after other windows in the same slots, and at twice the batch width: the same answer
    (one step and rollouts). Every window has two pucks pressed together, so a slot's contact history would show."""
    width = 4
    mine, others = pressed_pairs(width, seed=1, frames=INPUT_FRAMES + 3), pressed_pairs(width, seed=2, frames=8)
    oracle = SimulatorOracle(WORLD, width)
    inputs = torch.from_numpy(mine[:, :INPUT_FRAMES])
    first = oracle(inputs)
    torch.testing.assert_close(oracle(inputs), first, rtol=0, atol=0)
    oracle(torch.from_numpy(others[:, :INPUT_FRAMES]))
    torch.testing.assert_close(oracle(inputs), first, rtol=0, atol=0)
    wide = SimulatorOracle(WORLD, 2 * width)(torch.from_numpy(np.concatenate([others, mine])[:, :INPUT_FRAMES]))
    torch.testing.assert_close(wide[width:], first, rtol=0, atol=1e-12)
    rollout = oracle.rollout(mine, 3)
    oracle.rollout(others, 3)
    torch.testing.assert_close(oracle.rollout(mine, 3), rollout, rtol=0, atol=0)


def _config(tmp_path, predictor, method):
    overrides = [
        f"method={method}",
        f"run_dir={tmp_path / method}",
        f"predictor.checkpoint={predictor}",
        "predictor.batch_size=256",
        "agent.hidden=8",
        "frames=1500",
        "eval_every=750",
        "test_trials=1",
        "test_samples=500",
        "test_rollouts=16",
        "serial=true",
        "rollout.worlds_per_worker=8",
        "rollout.chunk_actions=8",
        "checkpoint_every_s=0",
    ]
    return load_config(ActiveConfig, None, overrides)


def test_the_curve_carries_the_measures_and_the_oracle(tmp_path, predictor_checkpoint):
    config = _config(tmp_path, predictor_checkpoint, "random")
    run, _ = prepare_run(config, resume=False)
    result = ActiveTrainer.from_config(config, run).train()
    curve = json.loads((tmp_path / "random" / CURVE_FILE).read_text())
    n = len(curve["frames"])
    assert n >= 2 and len(curve["contact_loss"]) == n
    assert set(curve["rollout_error_m"]) == {"30", "60", "120"} and all(
        len(v) == n for v in curve["rollout_error_m"].values()
    )
    assert curve["oracle"]["test_loss"] < curve["test_loss"][0]
    # The unit's summary gets the last evaluation's measures and the oracle's as flat numbers.
    assert result.measures["final_contact_loss"] == curve["contact_loss"][-1]
    assert result.measures["final_rollout_error_m_120"] == curve["rollout_error_m"]["120"][-1]
    assert result.measures["oracle_test_loss"] == curve["oracle"]["test_loss"]


def test_the_general_arm_plays_other_random_worlds(tmp_path, predictor_checkpoint):
    trainer = ActiveTrainer.from_config(_config(tmp_path, predictor_checkpoint, "general"), run=None)
    worker = RolloutWorker(0, trainer.worker_spec)
    worker.sample(400, 1.0)  # longer than an episode: the worlds restart with new setups
    setups = {json.dumps(s.to_list()) for s in worker.engine.simulator.setups}
    own = WorldSetup.parse(WORLD).to_list()
    assert len(setups) > 1 and json.dumps(own) not in setups
    same = RolloutWorker(0, ActiveTrainer.from_config(_config(tmp_path, predictor_checkpoint, "random")).worker_spec)
    assert {json.dumps(s.to_list()) for s in same.engine.simulator.setups} == {json.dumps(own)}
