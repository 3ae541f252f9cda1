"""Evaluation: baselines' rollout errors on constructed data; the Table 6.1 layout."""

import numpy as np
import pytest
import torch

from physlearn.data.shards import TrialSet
from physlearn.evaluation.predictor_table import LoadedPredictor, compute_test_losses, rollout_errors, table_6_1
from physlearn.models.factory import ModelConfig
from physlearn.models.lstm import WorldPredictor
from physlearn.world.constants import DT, FREE_DAMPING
from physlearn.world.layout import POS, VEL, puck_view


def _free_trials(n=3, t=80):
    frames = np.zeros((n, t, 22), dtype=np.float32)
    pucks = puck_view(frames)
    rng = np.random.default_rng(0)
    pos = rng.uniform(2, 4, size=(n, 4, 2))
    vel = rng.uniform(-0.5, 0.5, size=(n, 4, 2))
    for k in range(t):
        vel = vel * (1 - DT * FREE_DAMPING)
        pos = pos + DT * vel
        pucks[:, k, :, POS], pucks[:, k, :, VEL] = pos, vel
    return TrialSet(frames, np.zeros(n, bool), np.zeros(n, bool), {}, None)


def _zero_additive():
    model = WorldPredictor(ModelConfig(zero_init_output=True)).eval()
    return LoadedPredictor("zero.pt", model, torch.full((4,), 0.25), {"lr": 1e-4, "epoch": 10})


def test_rollouts_of_baselines_on_free_motion():
    trials = _free_trials()
    predictor = _zero_additive()
    rollouts = rollout_errors([predictor], trials, starts=32)
    errors = rollouts.means
    assert errors["constant_velocity"][60] < 1e-4
    # Inertia's error grows with the horizon; a zero-init Additive model is inertia exactly.
    assert errors["infinite_inertia"][1] < errors["infinite_inertia"][60]
    for h in (1, 5, 30, 60):
        assert errors["zero.pt"][h] == pytest.approx(errors["infinite_inertia"][h], abs=1e-6)
    assert errors["random"][1] > errors["infinite_inertia"][60]
    # The paired difference from constant velocity: inertia's own gap, an interval over the 3 trials around it.
    difference = rollouts.minus("constant_velocity", ["zero.pt"])["zero.pt"]
    for h in (1, 60):
        gap = errors["infinite_inertia"][h] - errors["constant_velocity"][h]
        assert difference[h]["mean"] == pytest.approx(gap, rel=1e-5)
        assert difference[h]["n"] == rollouts.n_trials == 3
        assert difference[h]["ci"][0] < gap < difference[h]["ci"][1] and difference[h]["ci"][0] > 0


def test_losses_and_table():
    trials = _free_trials()
    predictor = _zero_additive()
    losses = compute_test_losses([predictor], trials)
    assert losses["zero.pt"] == pytest.approx(losses["infinite_inertia"], rel=1e-6)
    assert losses["constant_velocity"] < 1e-10
    lines = table_6_1([predictor], losses)
    assert lines[0].startswith("| Model & baseline | Learning rate | 10 epochs")
    assert any(line.startswith("| Additive model | 0.0001 |") for line in lines)
    assert any("Infinite inertia baseline" in line for line in lines)


def test_oracle_follows_the_simulator(tmp_path):
    """Our simulator from each window's last frame, with the true setups: far below constant velocity
    on one step (collisions, forces and drags are all in it) and in rollouts, and scored in the tables."""
    from physlearn.data.generate import DataConfig, generate
    from physlearn.data.shards import load_trials
    from physlearn.evaluation.predictor_table import rollout_table

    config = DataConfig(
        name="t",
        trials=4,
        frames_per_trial=125,
        interactive_fraction=0.5,
        no_force_fraction=0.0,
        seed=5,
        trials_per_shard=4,
        workers=0,
    )
    generate(config, tmp_path / "set", progress=False)
    trials = load_trials(tmp_path / "set")
    predictor = _zero_additive()
    losses = compute_test_losses([predictor], trials)
    assert losses["oracle"] < 0.05 * losses["constant_velocity"]
    errors = rollout_errors([predictor], trials, starts=16).means
    for h in (1, 5, 30, 60):
        assert errors["oracle"][h] < errors["constant_velocity"][h]
    assert any(line.startswith("| Oracle") for line in table_6_1([predictor], losses))
    assert any(line.startswith("| Oracle") for line in rollout_table([predictor], errors))
    # Without the setups in the manifest there is no oracle (and no error).
    trials.manifest.pop("setups")
    assert "oracle" not in compute_test_losses([predictor], trials)


def test_world_gain_worlds_and_summary():
    """Held-out worlds have forces and avoid the excluded setups; the share is (general - own) / general per unit."""
    from physlearn.evaluation.world_gain import held_out_worlds, summarise, table
    from physlearn.world.setups import WorldSetup

    first = held_out_worlds(3, seed=7, excluded=set())
    again = held_out_worlds(3, seed=7, excluded={first[0]})
    assert all(w.has_forces for w in first) and first[0] not in again and len(set(again)) == 3
    rows = [
        {
            "checkpoint": "r.pt",
            "kind": "relational",
            "frames": 100,
            "seed": s,
            "world": WorldSetup.parse(w).to_list(),
            "loss_before": 1.0,
            "loss_general": 0.5,
            "loss_own": own,
            "share": (0.5 - own) / 0.5,
        }
        for s, (w, own) in enumerate([([3, 0, 0, 0, 0, 0, "A"], 0.4), ([0, 3, 0, 0, 0, 0, "B"], 0.45)])
    ]
    (entry,) = summarise(rows)
    assert entry["share"]["mean"] == pytest.approx(0.15) and entry["units"] == 2 and entry["worlds"] == 2
    assert entry["share"]["ci"][0] < 0.15 < entry["share"]["ci"][1]
    assert "0.150" in table([entry])[-1] and "| 2/2 |" in table([entry])[-1]
    # A second seed of the first world: its seeds are averaged before the interval, whose n is the worlds'.
    second_seed = {**rows[0], "seed": 2, "loss_own": 0.5, "share": 0.0}
    (entry,) = summarise([*rows, second_seed])
    assert entry["units"] == 3 and entry["share"]["n"] == 2
    assert entry["share"]["mean"] == pytest.approx((0.1 + 0.1) / 2)  # world A: (0.2 + 0.0) / 2; world B: 0.1


def test_table_rows_name_what_sets_a_run_apart():
    """Rows of one kind are told apart: the relational model with its free-motion rule, the lr schedule."""
    from physlearn.models.factory import build_predictor
    from physlearn.models.relational import RelationalConfig

    def label(free_motion, schedule):
        model = build_predictor(ModelConfig(kind="relational", relational=RelationalConfig(8, free_motion)))
        return LoadedPredictor("r.pt", model, torch.ones(4), {"config": {"lr_schedule": schedule}}).label

    assert label("none", "constant") == "Relational model"
    assert label("always", "constant") == "Relational model (free-motion rule: always)"
    assert label("predict", "cosine") == "Relational model (free-motion rule: predict, cosine lr)"
    assert _zero_additive().label == "Additive model"
