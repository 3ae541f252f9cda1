"""A unit's world inferred online (training/world_identification.py): the measures each unit's summary gains, and
the comparison that takes a conditioned predictor end to end."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest
import torch
from _argv import TINY_CROSS_PLAY
from _fixed_z import FixedZInference

from physlearn.config import config_to_dict, load_config
from physlearn.data.generate import DataConfig, generate
from physlearn.data.shards import load_trials
from physlearn.data.windows import WindowedSamples
from physlearn.evaluation.conditioned_rows import Z_INFERRED, Z_PRIOR, Z_TRUE, row_key
from physlearn.evaluation.identification_report import identification_section, identification_summary
from physlearn.evaluation.predictor_table import LoadedPredictor, compute_test_losses, table_6_1
from physlearn.experiments.comparison import compare
from physlearn.experiments.config import CompareConfig
from physlearn.experiments.figure_6_3 import ACTIVE, RANDOM, Figure63Config, figure_6_3
from physlearn.experiments.stages import DONE_FILE
from physlearn.inference.base import WorldJudgement
from physlearn.inference.config import SegmentConfig
from physlearn.inference.segments import SegmentObserver
from physlearn.models.factory import CHECKPOINT_FORMAT, ModelConfig, build_predictor, checkpoint_tensors
from physlearn.models.relational import RelationalConfig
from physlearn.models.world_latent import prior_mean, setup_latent
from physlearn.observer.config import ObserverConfig
from physlearn.observer.hypotheses import setup_codes
from physlearn.runs import save_checkpoint
from physlearn.training.active_config import ActiveConfig
from physlearn.training.world_identification import IdentificationConfig, UnitIdentification, for_unit
from physlearn.world.setups import WorldSetup

WORLD = [0, 3, 0, 3, -3, 0, "B"]
CHECKPOINTS = [30, 60, 120, 240]


def conditioned_model(zero_init_output: bool = False):
    """A small untrained conditioned model and its config (the inference's free step needs no training)."""
    torch.manual_seed(0)
    config = ModelConfig(
        kind="relational",
        zero_init_output=zero_init_output,
        relational=RelationalConfig(width=8, free_motion="predict", conditioned=True),
    )
    return build_predictor(config), config


@pytest.fixture(scope="module")
def world_trial(tmp_path_factory):
    """One 400-frame trial of WORLD with the random interactor, its windows as the unit's test set."""
    root = tmp_path_factory.mktemp("world")
    config = DataConfig(name="w", trials=1, frames_per_trial=400, setup=WORLD, interactive_fraction=1.0, seed=5)
    config.workers, config.trials_per_shard = 0, 1
    generate(config, root, progress=False)
    frames = load_trials(root).frames[0]
    windows = WindowedSamples(frames[None])
    return frames, windows.batch(np.arange(len(windows))), root


def chunks(frames: np.ndarray, actions: int = 16, restart_at: int | None = None):
    """The trial as a rollout stream of one world: 5 opening frames, then chunks of ``actions`` actions of 5."""
    body = frames[5:]
    steps = body[: len(body) // 5 * 5].reshape(-1, 5, frames.shape[1])
    for k in range(0, len(steps), actions):
        part = steps[k : k + actions]
        transition = np.ones((len(part), 1), dtype=bool)
        if restart_at is not None and k <= restart_at < k + len(part):
            transition[restart_at - k, 0] = False
        yield SimpleNamespace(
            stream=(0, 0),
            n_steps=len(part),
            frames=part[:, None],
            transition=transition,
            initial_obs=frames[None, :5] if k == 0 else None,
        )


def follow(world_trial, z, headroom_windows=0, ideal_hypotheses=0, **kwargs):
    frames, windows, _ = world_trial
    model, _ = conditioned_model()
    inference = FixedZInference(z)
    config = IdentificationConfig(
        checkpoints=CHECKPOINTS,
        regret_windows=200,
        headroom_windows=headroom_windows,
        ideal_hypotheses=ideal_hypotheses,
        ideal=ObserverConfig(sigma=0.01),
    )
    tracker = UnitIdentification(
        config, model, torch.full((4,), 0.25), WorldSetup.parse(WORLD), windows, inference=inference
    )
    for chunk in chunks(frames, **kwargs):
        tracker.watch(chunk)
    return tracker, inference


def test_true_z_answers_everything_and_leaves_no_regret(world_trial):
    tracker, inference = follow(world_trial, setup_latent(WorldSetup.parse(WORLD)), headroom_windows=20)
    summary = tracker.summary()
    keys = [str(c) for c in CHECKPOINTS]
    assert inference.judged_at == CHECKPOINTS  # observed in pieces that end on the checkpoints
    assert list(summary["identification_regret"]) == keys
    assert summary["judgement_accuracy"] == {"force": dict.fromkeys(keys, 1.0), "mass": dict.fromkeys(keys, 1.0)}
    assert all(r == 0.0 for r in summary["identification_regret"].values())
    # the prior mixture predicts worse than the true setup in a world with forces
    assert summary["headroom_world_specific"] > 0
    assert tracker.record["z"] == pytest.approx(list(setup_latent(WorldSetup.parse(WORLD))))
    # the unit's predictor predicts with the inferred z (any inference's, set after every observe)
    np.testing.assert_allclose(tracker.model.world.numpy(), setup_latent(WorldSetup.parse(WORLD)))


def test_prior_mean_scores_the_priors_answers(world_trial):
    """z at the prior mean answers "no force" and "same mass": right on WORLD's three pairs without force only;
    the ideal observer beside it (little noise, 16 setups with the true one) on the same frames knows the world."""
    tracker, _ = follow(world_trial, prior_mean(), ideal_hypotheses=16)
    summary = tracker.summary()
    force_codes, heavy = setup_codes(WorldSetup.parse(WORLD))
    prior = WorldJudgement.from_latent(prior_mean())
    expected_force = float(np.mean(prior.force_codes == force_codes))
    assert expected_force == 0.5 and prior.heavy_code != heavy
    assert set(summary["judgement_accuracy"]["force"].values()) == {expected_force}
    assert set(summary["judgement_accuracy"]["mass"].values()) == {0.0}
    assert all(r != 0.0 for r in summary["identification_regret"].values())
    ideal = summary["ideal_judgement_accuracy"]
    assert list(ideal["force"]) == [str(c) for c in CHECKPOINTS]
    assert ideal["force"]["240"] == 1.0 and ideal["mass"]["240"] == 1.0


def test_a_restart_ends_the_followed_world(world_trial):
    tracker, inference = follow(world_trial, prior_mean(), restart_at=20)  # frames 5 + 20 x 5 = 105: before 120
    assert inference.judged_at == [30, 60] and tracker.done


def test_unconditioned_predictors_and_the_general_arm_record_nothing(world_trial):
    _, windows, _ = world_trial
    model = build_predictor(ModelConfig(kind="relational", relational=RelationalConfig(width=8)))
    tracker = UnitIdentification(IdentificationConfig(), model, torch.ones(4), WorldSetup.parse(WORLD), windows)
    assert not tracker.enabled and tracker.summary() == {}
    conditioned, _ = conditioned_model()
    predictor = SimpleNamespace(model=conditioned, weights=torch.ones(4))
    general = load_config(ActiveConfig, None, ["method=general"])  # random worlds: the unit's setup is not theirs
    assert for_unit(general, predictor, None, np.arange(3), {}).summary() == {}


def test_report_means_per_method():
    units = {
        "random": [
            {
                "identification_regret": {"30": 0.2, "60": 0.1},
                "headroom_world_specific": 0.5,
                "judgement_accuracy": {"force": {"30": 0.5, "60": 1.0}, "mass": {"30": 0.0, "60": 1.0}},
            },
            {
                "identification_regret": {"30": 0.4},
                "headroom_world_specific": 0.3,
                "judgement_accuracy": {"force": {"30": 1.0}, "mass": {"30": 1.0}},
                "ideal_judgement_accuracy": {"force": {"30": 0.5}, "mass": {"30": 0.0}},
            },
        ],
        "passive": [{"behaviour": {}}],  # an unconditioned unit: no identification
    }
    summary = identification_summary(units)
    assert set(summary) == {"random"}
    random = summary["random"]
    assert random["identification_regret"] == pytest.approx({"30": 0.3, "60": 0.1})
    assert random["judgement_accuracy"]["force"] == pytest.approx({"30": 0.75, "60": 1.0})
    assert random["headroom_world_specific"] == pytest.approx(0.4) and random["units"] == 2
    assert random["ideal_judgement_accuracy"] == {"force": {"30": 0.5}, "mass": {"30": 0.0}}
    section = identification_section(units)
    assert (
        "| random | 2 | 0.75 / 0.5 | 1 / 1 |" in section and "| random: ideal observer | 1 | 0.5 / 0 | - |" in section
    )


@pytest.fixture(scope="module")
def conditioned_checkpoint(tmp_path_factory) -> str:
    model, config = conditioned_model()
    meta = {"format": CHECKPOINT_FORMAT, "model": config_to_dict(config), "step": 0}
    root = tmp_path_factory.mktemp("conditioned")
    return str(save_checkpoint(root / "predictor", checkpoint_tensors(model, torch.full((4,), 0.25)), meta))


def test_comparison_with_a_conditioned_predictor(tmp_path, conditioned_checkpoint):
    """Serial, one world, random and passive: every unit infers its world and its summary.json has the measures;
    the report shows them per method."""
    checkpoint = conditioned_checkpoint
    overrides = [
        f"run_dir={tmp_path / 'cmp'}",
        "worlds=1",
        "seeds=1",
        "serial=true",
        "parallel_units=1",
        "video_actions=0",
        "methods=[random, passive]",
        f"pretrain.predictor_checkpoint={checkpoint}",
        "active.frames=600",
        "active.eval_every=300",
        "active.test_trials=1",
        "active.test_samples=300",
        "active.test_rollouts=4",
        "active.predictor.batch_size=128",
        "active.rollout.worlds_per_worker=2",
        "active.rollout.chunk_actions=8",
        "active.knowledge.worlds=0",
        "active.identification.checkpoints=[30, 60, 120, 240]",
        "active.identification.headroom_windows=20",
        "active.identification.regret_windows=200",
        *TINY_CROSS_PLAY,
    ]
    report = compare(load_config(CompareConfig, None, overrides), progress=False, log=lambda line: None)
    for method in ("random", "passive"):
        unit = json.loads((tmp_path / "cmp" / "units" / method / "world00_seed0" / "summary.json").read_text())
        assert list(unit["judgement_accuracy"]["force"]) == ["30", "60", "120", "240"]
        assert set(unit["identification_regret"]) == {"30", "60", "120", "240"}
        assert unit["headroom_world_specific"] > 0
        print(method, unit["judgement_accuracy"], unit["identification_regret"])
        # gradient inference on the free step: the pair forces of the dissertation's world from 240 frames
        assert unit["judgement_accuracy"]["force"]["240"] >= 5 / 6
    summary = json.loads((tmp_path / "cmp" / "summary.json").read_text())
    assert set(summary["identification"]) == {"random", "passive"}
    text = report.read_text()
    assert "## World identification" in text and "(identification.png)" in text
    assert (tmp_path / "cmp" / "identification.png").stat().st_size > 0  # the judgement curve


def test_table_6_1_rows_by_z(world_trial):
    """A conditioned model gets Table 6.1 rows with z true, inferred from 240 frames and at the prior mean. With a
    zero output layer the network adds nothing, so the rows differ by the free step's pair forces alone: z true
    beats the prior mean, and the learned observer's z from 240 noise-free frames recovers (almost) all of it."""
    _, _, root = world_trial
    model, _ = conditioned_model(zero_init_output=True)
    predictor = LoadedPredictor("cond.pt", model.eval(), torch.full((4,), 0.25), {"lr": 1e-3, "epoch": 1})
    losses = compute_test_losses([predictor], load_trials(root))
    true, inferred, prior = (losses[row_key("cond.pt", row)] for row in (Z_TRUE, Z_INFERRED, Z_PRIOR))
    print(f"z true {true:.6g}, inferred {inferred:.6g}, prior {prior:.6g}")
    assert true < prior and abs(inferred - true) < 0.1 * (prior - true)
    lines = table_6_1([predictor], losses)
    assert any(
        line.startswith("| Relational model (setup-conditioned, free-motion rule: predict), z true |") for line in lines
    )
    rows = [line.split(" | ")[0].split(", ")[-1] for line in lines if ", z " in line]
    assert rows == [Z_TRUE, Z_INFERRED, Z_PRIOR]  # in the order, after the model's own row


def test_figure_6_3_chains_infer_their_world(tmp_path, conditioned_checkpoint):
    """Each chain's z comes from its own recording's first episode (155 frames: the 30, 60 and 120 checkpoints),
    its continued training and tests use it, and the report shows the chains' identification."""
    overrides = [
        f"run_dir={tmp_path / 'fig'}",
        f"pretrain.predictor_checkpoint={conditioned_checkpoint}",
        "catch_agent=false",
        "held_out_worlds=0",
        "seeds=1",
        "loops=1",
        "agent_actions=100",
        "agent_worlds=2",
        "agent_batch=16",
        "agent_hidden=8",
        "episodes=1",
        "episode_actions=30",
        "epochs=1",
        "test_trials=1",
        "test_samples=100",
        "test_rollouts=0",
        "identification.headroom_windows=5",
    ]
    report = figure_6_3(load_config(Figure63Config, None, overrides), progress=False, log=lambda line: None)
    loop = json.loads((tmp_path / "fig" / "units" / "world00_seed0" / "loop1" / DONE_FILE).read_text())
    for chain in (ACTIVE, RANDOM):
        identified = loop["chains"][chain]["tests"][0]["identification"]
        assert list(identified["judgement_accuracy"]["force"]) == ["30", "60", "120"]
    text = report.read_text()
    assert "## World identification" in text and f"| {ACTIVE} | 2 |" in text  # 2 worlds x 1 seed x 1 loop


def test_segment_observer_through_noise(tmp_path):
    """The learned observer through perceptual noise: its posterior sums to one; on 120 noise-free frames of a world
    where every puck feels a force, little noise (1 cm) leaves it far more certain than people's noise (1.5 m) does:
    through that noise identification is still incomplete (measured: 0 against 7.5 nats after 600 frames)."""
    world = [3, -3, 3, -3, 3, -3, "B"]
    config = DataConfig(name="s", trials=1, frames_per_trial=120, setup=world, interactive_fraction=0.0, seed=8)
    config.workers, config.trials_per_shard = 0, 1
    generate(config, tmp_path, progress=False)
    frames = load_trials(tmp_path).frames[0]
    model, _ = conditioned_model()
    entropy = {}
    for sigma in (0.01, 1.5):
        observer = SegmentObserver(model, torch.ones(4), SegmentConfig(sigma=sigma))
        observer.observe(frames)
        assert observer.frames_scored > 0
        assert np.exp(observer.log_probabilities()).sum() == pytest.approx(1.0, abs=1e-9)
        entropy[sigma] = observer.uncertainty()
    print(entropy)
    assert entropy[1.5] > entropy[0.01] + 2.0  # nats
