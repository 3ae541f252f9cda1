"""How much the RQN trains at the defaults, what its replay holds in the separate framework, and the catch row."""

from __future__ import annotations

import numpy as np
from _argv import TINY_ACTIVE

from physlearn.config import load_config
from physlearn.config_files import resolve_config_path
from physlearn.experiments.config import CompareConfig
from physlearn.methods import METHOD_SPECS
from physlearn.training.active import ActiveConfig, ActiveTrainer
from physlearn.world.constants import FRAMES_PER_ACTION
from physlearn.world.layout import POS, puck_view

#: The shared tiny active-learning scale, logging at every chunk.
TINY = [*TINY_ACTIVE, "log_every_s=0"]


def _config(tmp_path, predictor, method, *extra):
    return load_config(
        ActiveConfig,
        None,
        [f"predictor.checkpoint={predictor}", f"method={method}", f"run_dir={tmp_path / method}", *TINY, *extra],
    )


def test_defaults_make_an_update_per_ten_actions_and_copy_the_target_twenty_times_per_unit():
    """Counts implied by the defaults of every unit of `physlearn experiment compare` and `physlearn run`."""
    for name in ("compare", "run"):
        config = load_config(CompareConfig, resolve_config_path(name), [])
        active, rqn = config.active, config.active.rqn
        updates_per_action = rqn.replay_ratio / rqn.agent.batch_size
        assert rqn.agent.batch_size == 512 and updates_per_action >= 0.1, name
        concurrent_actions = active.frames // FRAMES_PER_ACTION - rqn.learn_start
        assert concurrent_actions * updates_per_action / rqn.agent.target_update_every >= 20, name
        loops = active.frames // active.separate.frames_per_loop
        separate_actions = loops * active.separate.agent_actions_per_loop - rqn.learn_start
        assert separate_actions * updates_per_action / rqn.agent.target_update_every >= 20, name
        assert "catch" in config.methods, name  # the reader sees what curiosity changed


def test_concurrent_unit_counts_its_updates_per_action_and_target_copies(tmp_path, predictor_checkpoint):
    # The defaults' replay ratio, batch and target period; a learn start of one chunk so a tiny run trains.
    config = _config(
        tmp_path, predictor_checkpoint, "concurrent", "frames=12000", "eval_every=6000", "rqn.learn_start=64"
    )
    rqn, defaults = config.rqn, ActiveConfig().rqn
    assert (
        rqn.replay_ratio == defaults.replay_ratio
        and rqn.agent.target_update_every == defaults.agent.target_update_every
    )
    result = ActiveTrainer.from_config(config, run=None).train()
    actions = result.progress.agent_actions
    assert actions == result.counters.actions >= 12000 // FRAMES_PER_ACTION  # every action of the run trains the agent
    expected = (actions - 64) * rqn.replay_ratio / rqn.agent.batch_size  # updates owed after the learn start
    assert abs(result.agent.rqn_updates - expected) <= 1 + 64 * rqn.replay_ratio / rqn.agent.batch_size
    assert result.agent.rqn_updates / actions >= 0.1
    assert result.agent.target_copies == result.agent.rqn_updates // rqn.agent.target_update_every > 0


def test_separate_replay_holds_only_agent_phase_transitions_with_their_reward(tmp_path, predictor_checkpoint):
    """Play-phase transitions leave the agent's replay: every stored transition carries the frozen loss reward."""
    config = _config(
        tmp_path,
        predictor_checkpoint,
        "separate",
        "frames=4500",
        "eval_every=2000",
        "learn_start=64",
        "separate.agent_actions_per_loop=256",
        "separate.frames_per_loop=2000",
    )
    trainer = ActiveTrainer.from_config(config, run=None)
    kept_rewards = []  # the (processed) rewards of every chunk the agent's replay took in

    def on_chunk(program, chunk):
        if program.replay.transitions_added > sum(len(r) for r in kept_rewards):
            kept_rewards.append(chunk.rewards[chunk.transition])

    trainer.loop.on_chunk = on_chunk
    result = trainer.train()
    replay = trainer.replay
    assert result.progress.loops >= 2 and result.progress.agent_actions == replay.transitions_added
    assert replay.transitions_added == sum(len(r) for r in kept_rewards)
    # no play-phase action was kept
    assert result.progress.agent_actions * FRAMES_PER_ACTION == result.progress.agent_frames
    # the rewards in replay are those the agent phases computed (catch/approach + the frozen predictor's loss)
    stored_rewards = np.sort(replay.rewards[replay.transition])
    assert np.allclose(stored_rewards, np.sort(np.concatenate(kept_rewards)))
    # and every stored state links to the observation before it, across the skipped play phases
    batch = replay.sample(256)
    states, next_states = (replay.encoding.frames(s) for s in (batch.states, batch.next_states))  # the RQN's inputs
    step = np.abs(puck_view(next_states[:, 0])[..., POS] - puck_view(states[:, -1])[..., POS])
    assert step.max() < 0.3  # one frame apart (pucks move at most ~0.17 m a frame), not a play phase apart
    # the intrinsic reward is recorded per loop, at its start and its end
    loops = result.intrinsic_by_loop
    assert [r["loop"] for r in loops] == list(range(1, len(loops) + 1)) and len(loops) >= 2
    # and the agent's intrinsic return on the same probe worlds before and after each agent phase
    assert all(
        np.isfinite(r["return_before"]) and r["return_rise"] == r["return_after"] - r["return_before"] for r in loops
    )
    assert all(0 <= r["holding_fraction_before"] <= 1 and 0 <= r["holding_fraction_after"] <= 1 for r in loops)
    assert all(
        r["actions"] >= 256 and np.isfinite(r["start"]) and np.isfinite(r["end"]) and r["rqn_updates"] >= 0
        for r in loops
    )


def test_the_catch_row_plays_the_catch_agent_and_never_learns(tmp_path, predictor_checkpoint):
    spec = METHOD_SPECS["catch"]
    assert spec.player == "agent" and spec.signal is None and not spec.agent_learns
    assert not any(phase.intrinsic_reward for phase in spec.phases)
    config = _config(tmp_path, predictor_checkpoint, "catch", "frames=3000", "eval_every=1500")
    trainer = ActiveTrainer.from_config(config, run=None)
    versions = []
    trainer.loop.on_chunk = lambda program, chunk: versions.append(chunk.version)
    result = trainer.train()
    assert result.progress.frames >= 3000 and result.agent.rqn_updates == 0 and result.progress.agent_actions == 0
    assert min(versions) >= 0 and len(trainer.replay) == 0
    behaviour = result.behaviour
    assert behaviour["frames"] == result.progress.frames and 0 <= behaviour["holding_fraction"] <= 1


def test_extrinsic_weight_scales_catch_and_approach_in_the_rewarded_phase(tmp_path, predictor_checkpoint):
    rewards = {}
    for weight in (0, 1):
        config = _config(
            tmp_path / str(weight),
            predictor_checkpoint,
            "concurrent",
            "frames=2000",
            "eval_every=2000",
            "learn_start=64",
            "intrinsic.lambda_free=0",
            "intrinsic.lambda_held=0",
            f"intrinsic.extrinsic_weight={weight}",
        )
        trainer = ActiveTrainer.from_config(config, run=None)
        trainer.train()
        rewards[weight] = trainer.replay.rewards[trainer.replay.transition]
    assert np.all(rewards[0] == 0)  # curiosity only, and its lambda is 0
    assert np.any(rewards[1] > 0)  # approach (and catch) rewards
