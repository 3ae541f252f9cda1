"""The relational predictor: shapes, selection by kind, checkpoint round trip, that its network learns a
pair force law from simulated data (better than the LSTM at the same steps, and tied to which pair), and
that its free-motion rule is the world's own step where no contact, wall or hold can act."""

import numpy as np
import pytest
import torch

from physlearn.config import config_to_dict
from physlearn.data.windows import INPUT_FRAMES, WindowedSamples
from physlearn.errors import InputError
from physlearn.models.baselines import constant_velocity
from physlearn.models.factory import (
    CHECKPOINT_FORMAT,
    ModelConfig,
    build_predictor,
    checkpoint_tensors,
    model_from_checkpoint,
)
from physlearn.models.lstm import WorldPredictor, weighted_loss
from physlearn.models.relational import (
    EDGE_FEATURES,
    EDGES,
    NODE_FEATURES,
    RelationalConfig,
    RelationalPredictor,
    contact_gate,
    edge_features,
    node_features,
    pair_geometry,
)
from physlearn.world.constants import (
    CENTRE_X_MAX,
    CENTRE_X_MIN,
    CENTRE_Y_MAX,
    CENTRE_Y_MIN,
    DT,
    PUCK_AREA,
    PUCK_RADIUS,
)
from physlearn.world.cursor import Action
from physlearn.world.layout import HELD, puck_view
from physlearn.world.setups import WorldSetup
from physlearn.world.simulator import BatchedWorlds
from physlearn.world.start_states import sample_starts

WEIGHTS = torch.full((4,), 0.25)
#: Margin (m) by which the pucks of a kept window stay clear of contacts.
CLEARANCE = 0.05
#: Only pucks A and B attract (G = 3): a world whose law depends on which pair it is.
PAIR_LAW = WorldSetup.parse([3, 0, 0, 0, 0, 0, "same"])
#: The PAIR_LAW world's true pair-force coefficient ``dt G M_j`` (G = 3, light pucks), for both A <- B and B <- A.
TRUE_K_AB = DT * 3 * PUCK_AREA
#: The network alone (no free-motion rule), so that what is tested is what the network learns.
NETWORK_ONLY = RelationalConfig(width=32, free_motion="none")
#: The same with the free-motion rule in place in training too.
WITH_RULE = RelationalConfig(width=32, free_motion="always")


def _simulated(worlds=96, frames=40, seed=0):
    """Frames (worlds, frames, 22) of slow passive pucks in the PAIR_LAW world."""
    sim = BatchedWorlds(worlds)
    sim.reset_worlds(
        np.arange(worlds), [PAIR_LAW] * worlds, sample_starts(np.random.default_rng(seed), worlds, speed_limit=1.0)
    )
    steps = [sim.step_frame(np.full(worlds, Action.NONE), first_of_action=False).copy() for _ in range(frames)]
    return np.stack(steps, axis=1).astype(np.float32)


def _windows(frames):
    """Windows whose pucks are clear of each other and the walls from the first input to the target frame:
    their motion is free flight plus the pair force, so the loss measures how well the law is learned."""
    samples = WindowedSamples(frames)
    x, y = samples.batch(np.arange(len(samples)))
    pos = np.concatenate([puck_view(x)[..., :2], y.reshape(len(y), 1, 4, 4)[..., :2]], axis=1)  # (N, 6, 4, 2)
    gaps = np.linalg.norm(pos[:, :, :, None] - pos[:, :, None, :], axis=-1) + 10 * np.eye(4)
    walls = np.minimum(pos - [CENTRE_X_MIN, CENTRE_Y_MIN], [CENTRE_X_MAX, CENTRE_Y_MAX] - pos)
    clear = (gaps.min(axis=(1, 2, 3)) > 2 * PUCK_RADIUS + CLEARANCE) & (walls.min(axis=(1, 2, 3)) > CLEARANCE)
    return torch.from_numpy(x[clear]), torch.from_numpy(y[clear])


def _train(model, x, y, steps=200, batch=64, lr=3e-3):
    torch.manual_seed(0)
    model.fit_normalisation(x, y)
    optimizer = torch.optim.Adam(model.parameters(), lr=lr)
    rng = np.random.default_rng(0)
    for _ in range(steps):
        idx = torch.from_numpy(rng.integers(0, len(x), size=batch))
        loss = weighted_loss(model(x[idx]), y[idx], WEIGHTS)
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()
    return model.eval()


@pytest.fixture(scope="module", autouse=True)
def one_thread():
    """Small models train fastest on one thread (and leave the other core to the neighbours)."""
    previous = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(previous)


@pytest.fixture(scope="module")
def pair_law_data():
    train = _windows(_simulated(seed=0))
    test = _windows(_simulated(worlds=48, seed=1))
    return train, test


@pytest.fixture(scope="module")
def trained_relational(pair_law_data):
    (x, y), _ = pair_law_data
    torch.manual_seed(0)
    return _train(build_predictor(ModelConfig(kind="relational", relational=NETWORK_ONLY)), x, y)


def _loss(model, x, y):
    with torch.no_grad():
        return float(weighted_loss(model(x), y, WEIGHTS))


def test_shapes_and_selection_by_kind():
    model = build_predictor(ModelConfig(kind="relational", relational=RelationalConfig(width=16)))
    assert isinstance(model, RelationalPredictor)
    assert isinstance(build_predictor(ModelConfig(kind="additive")), WorldPredictor)
    frames = torch.rand(3, INPUT_FRAMES, 22) * 3 + 0.5
    assert model(frames).shape == (3, 16)
    assert node_features(frames).shape == (3, 4, NODE_FEATURES)
    assert edge_features(frames).shape == (3, 12, EDGE_FEATURES)


def _literal_decoded_change(model: RelationalPredictor, frames: torch.Tensor) -> torch.Tensor:
    """The interaction network as written: the edge function on every ordered pair's [receiver, sender, edge]
    inputs, its effects weighted by the pair gains and summed per receiver, then the node function."""
    nodes = model.node_encoder((node_features(frames) - model.node_mean) / model.node_std)
    edges = (edge_features(frames) - model.edge_mean) / model.edge_std
    effects = [torch.zeros(len(frames), nodes.shape[-1]) for _ in range(4)]
    for k, (i, j) in enumerate(EDGES):
        first = model.edge_receiver(nodes[:, i]) + model.edge_sender(nodes[:, j]) + model.edge_input(edges[:, k])
        effects[i] = effects[i] + (1 + model.pair_gain[k]) * model.edge_function(first)
    return model.node_function(torch.cat([nodes, torch.stack(effects, dim=1)], dim=-1))


def test_the_fast_edge_computation_is_the_literal_interaction_network():
    """The batched, rewritten edge computation (``_decoded_change``) equals the per-pair form, gains included."""
    torch.manual_seed(0)
    model = build_predictor(ModelConfig(kind="relational", relational=RelationalConfig(width=16)))
    with torch.no_grad():
        model.pair_gain.normal_(0.0, 0.5)  # distinct gains per pair: a wrong pairing or bias term shows
        for module in model.modules():
            if isinstance(module, torch.nn.Linear):
                module.weight.normal_(0.0, 0.5)  # also the decoder (which may start at zero)
                if module.bias is not None:
                    module.bias.normal_(0.0, 0.5)
    frames = torch.rand(6, INPUT_FRAMES, 22) * 3 + 0.5
    with torch.no_grad():
        fast = model._decoded_change(frames, pair_geometry(puck_view(frames[:, -1])[..., :2]))
        torch.testing.assert_close(fast, _literal_decoded_change(model, frames), rtol=1e-4, atol=1e-5)


def test_zero_output_is_semi_implicit_free_motion():
    """With a zero node function and no learned forces, the network moves each puck on at its velocity."""
    model = build_predictor(ModelConfig(kind="relational", zero_init_output=True, relational=NETWORK_ONLY))
    frames = torch.rand(4, INPUT_FRAMES, 22) * 3 + 0.5
    last = puck_view(frames[:, -1])
    expected = torch.cat([last[..., :2] + last[..., 2:] / 60, last[..., 2:]], dim=-1).reshape(4, 16)
    torch.testing.assert_close(model(frames), expected)


def test_checkpoint_round_trip(pair_law_data, trained_relational):
    _, (x, _) = pair_law_data
    config = trained_relational.config
    meta = {"format": CHECKPOINT_FORMAT, "model": config_to_dict(config)}
    tensors = checkpoint_tensors(trained_relational, WEIGHTS)
    loaded, weights = model_from_checkpoint("r.pt", tensors, meta)
    assert isinstance(loaded, RelationalPredictor) and weights.shape == (4,)
    torch.testing.assert_close(loaded.eval()(x[:50]), trained_relational(x[:50]))
    torch.testing.assert_close(loaded.node_std, trained_relational.node_std)  # the fitted normalisers travel too
    meta["model"]["relational"]["width"] = 8
    with pytest.raises(InputError, match="relational predictor of width 8"):
        model_from_checkpoint("r.pt", tensors, meta)


def test_learns_a_pair_force_law_better_than_the_lstm(pair_law_data, trained_relational):
    (x, y), (x_test, y_test) = pair_law_data
    torch.manual_seed(0)
    lstm = _train(build_predictor(ModelConfig(kind="additive", hidden=22)), x, y)
    relational = _loss(trained_relational, x_test, y_test)
    free_motion = float(weighted_loss(constant_velocity(x_test), y_test, WEIGHTS))
    assert relational < 0.5 * _loss(lstm, x_test, y_test)
    assert relational < 0.5 * free_motion  # it learned the attraction, not only free motion
    k_ab, k_ba = (trained_relational.pair_force[EDGES.index(edge)].item() for edge in ((0, 1), (1, 0)))
    assert k_ab == pytest.approx(TRUE_K_AB, rel=0.02) and k_ba == pytest.approx(TRUE_K_AB, rel=0.02)


def test_with_the_free_motion_rule_the_pair_forces_learn_the_law(pair_law_data):
    """In free flight the rule carries the last step's force on by the learned pair forces' change, so training
    on it fits ``k_ij`` to the world's ``dt G M_j``: the hidden force law, read off the model's parameters."""
    (x, y), (x_test, y_test) = pair_law_data
    torch.manual_seed(0)
    model = _train(build_predictor(ModelConfig(kind="relational", relational=WITH_RULE)), x, y)
    for edge in ((0, 1), (1, 0)):
        assert model.pair_force[EDGES.index(edge)].item() == pytest.approx(TRUE_K_AB, rel=0.01)
    others = [model.pair_force[k].item() for k, edge in enumerate(EDGES) if set(edge) != {0, 1}]
    assert max(abs(k) for k in others) < 0.05 * TRUE_K_AB  # the pairs that do not attract learn no force
    free_motion = float(weighted_loss(constant_velocity(x_test), y_test, WEIGHTS))
    assert _loss(model, x_test, y_test) < 0.01 * free_motion


def test_which_pair_attracts_matters(pair_law_data, trained_relational):
    """Relabel the pucks (A <-> C): a model that learned that A and B attract now predicts wrongly."""
    _, (x, y) = pair_law_data
    swap = [2, 1, 0, 3]
    x_swapped = x.clone()
    puck_view(x_swapped)[...] = puck_view(x)[..., swap, :]
    with torch.no_grad():
        back = trained_relational(x_swapped).reshape(len(x), 4, 4)[:, swap].reshape(len(x), -1)
    assert float(weighted_loss(back, y, WEIGHTS)) > 2 * _loss(trained_relational, x, y)


def test_pretrain_by_config_fits_the_normalisers_and_resumes(tmp_path):
    """``model.kind: relational`` flows through pre-training: normalisers fitted on the training windows,
    a checkpoint that loads as a relational predictor, and a resume that continues it."""
    from physlearn.data.generate import DataConfig, generate
    from physlearn.evaluation.predictor_table import load_predictor
    from physlearn.training.pretrain_predictor import PretrainConfig, pretrain

    for name, seed in (("train", 1), ("test", 2)):
        generate(
            DataConfig(name=name, trials=2, frames_per_trial=105, seed=seed, trials_per_shard=2, workers=0),
            tmp_path / name,
            progress=False,
        )
    config = PretrainConfig(
        run_dir=str(tmp_path / "run"),
        train_data=str(tmp_path / "train"),
        test_data=str(tmp_path / "test"),
        epochs=1,
        batch_size=16,
        epoch_samples=64,
        test_samples=50,
        seed=0,
    )
    config.model = ModelConfig(kind="relational", relational=RelationalConfig(width=8))
    first = pretrain(config, progress=False)
    loaded = load_predictor(first["checkpoint"])
    assert isinstance(loaded.model, RelationalPredictor) and loaded.model.config.relational.width == 8
    assert not torch.equal(loaded.model.change_std, torch.ones(4))
    config.epochs = 2
    second = pretrain(config, resume=True, progress=False)
    assert second["epochs"] == 2 and second["steps"] == 2 * first["steps"]
    torch.testing.assert_close(load_predictor(second["checkpoint"]).model.node_mean, loaded.model.node_mean)


def _frames(pos, vel=None, held=None, batch=1):
    """Five identical-looking input frames (1, 5, 22) of pucks at ``pos`` (4, 2) moving at ``vel`` (4, 2);
    each frame's positions are the next one's moved back by ``dt vel``, so the motion is consistent."""
    pos = torch.tensor(pos, dtype=torch.float32)
    vel = torch.zeros(4, 2) if vel is None else torch.tensor(vel, dtype=torch.float32)
    frames = torch.zeros(batch, INPUT_FRAMES, 22)
    frames[..., :2] = 3.0
    for k in range(INPUT_FRAMES):
        pucks = puck_view(frames[:, k])
        pucks[..., :2] = pos - (INPUT_FRAMES - 1 - k) * DT * vel
        pucks[..., 2:] = vel
    if held is not None:
        frames[:, held[1], HELD.start + held[0]] = 1.0
    return frames


#: Four pucks well apart and away from the walls.
APART = [[1.5, 1.2], [4.5, 1.2], [1.5, 2.8], [4.5, 2.8]]


def test_contact_gate_opens_near_walls_and_pucks_and_while_held():
    assert contact_gate(_frames(APART)).flatten().tolist() == [0.0] * 4
    near_wall = [[CENTRE_X_MIN + 0.005, 1.2], *APART[1:]]
    assert contact_gate(_frames(near_wall)).flatten().tolist() == [1.0, 0.0, 0.0, 0.0]
    touching = [APART[0], [1.5 + 2 * PUCK_RADIUS + 0.003, 1.2], *APART[2:]]
    assert contact_gate(_frames(touching)).flatten().tolist() == [1.0, 1.0, 0.0, 0.0]
    # 0.015 m of clearance: half way between contact (0.01) and free motion (0.02)
    between = [[CENTRE_X_MIN + 0.015, 1.2], *APART[1:]]
    assert contact_gate(_frames(between)).flatten()[0].item() == pytest.approx(0.5, abs=1e-3)
    # held two frames ago, free now: the last step still carried the cursor's pull
    assert contact_gate(_frames(APART, held=(2, 2))).flatten().tolist() == [0.0, 0.0, 1.0, 0.0]
    # heading for the wall at 3 m/s, 0.03 m from it: the next free step ends past it
    heading = [[0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [3.0, 0.0]]
    at_wall = [*APART[:3], [CENTRE_X_MAX - 0.03, 2.8]]
    assert contact_gate(_frames(at_wall, vel=heading)).flatten().tolist() == [0.0, 0.0, 0.0, 1.0]


def test_free_motion_rule_is_the_worlds_step_and_follows_the_learned_forces():
    """Untrained, with the gate shut, the model repeats the last step's force under damping: far better than
    constant velocity in the attracting world, and better still once the pair forces hold the world's value."""
    torch.manual_seed(0)
    x, y = _windows(_simulated(worlds=48, seed=3))  # free flight 0.05 m clear of contacts
    model = build_predictor(ModelConfig(kind="relational", relational=RelationalConfig(16, "always"))).eval()
    assert float(contact_gate(x).max()) == 0.0
    untrained = _loss(model, x, y)
    assert untrained < 0.01 * float(weighted_loss(constant_velocity(x), y, WEIGHTS))
    with torch.no_grad():
        for edge in ((0, 1), (1, 0)):
            model.pair_force[EDGES.index(edge)] = TRUE_K_AB
    with_forces = _loss(model, x, y)
    assert with_forces < 0.5 * untrained
    # the network's output is ignored in free motion: shifting its decoder changes nothing
    with torch.no_grad():
        model.node_function[-1].bias.add_(5.0)
        assert _loss(model, x, y) == with_forces
        torch.testing.assert_close(model(x), _reference_free_step(x, model))


def _reference_free_step(x, model):
    """The world's step written out for one puck at a time: ``v' = (v + a)(1 - dt c)``, ``x' = x + dt v'``."""
    from physlearn.world.constants import FREE_DAMPING

    damping = 1 - DT * FREE_DAMPING
    out = torch.empty(len(x), 4, 4)
    pucks = puck_view(x)
    for i in range(4):
        force_now, force_before = torch.zeros(len(x), 2), torch.zeros(len(x), 2)
        for k, (receiver, sender) in enumerate(EDGES):
            if receiver != i:
                continue
            for force, frame in ((force_now, -1), (force_before, -2)):
                rel = pucks[:, frame, sender, :2] - pucks[:, frame, i, :2]
                force += model.pair_force[k].detach() * rel / rel.norm(dim=-1, keepdim=True) ** 3
        last_force = pucks[:, -1, i, 2:] / damping - pucks[:, -2, i, 2:]
        vel = (pucks[:, -1, i, 2:] + last_force + force_now - force_before) * damping
        out[:, i] = torch.cat([pucks[:, -1, i, :2] + DT * vel, vel], dim=-1)
    return out.reshape(len(x), 16)


def test_the_rule_travels_with_a_checkpoint_and_older_checkpoints_load_without_it():
    assert RelationalConfig().free_motion == "none"  # the default: the network predicts every puck
    model = build_predictor(ModelConfig(kind="relational", relational=RelationalConfig(8, "predict")))
    meta = {"format": CHECKPOINT_FORMAT, "model": config_to_dict(model.config)}
    tensors = checkpoint_tensors(model, WEIGHTS)
    assert model_from_checkpoint("new.pt", tensors, meta)[0].config.relational.free_motion == "predict"
    del meta["model"]["relational"]["free_motion"]
    assert model_from_checkpoint("old.pt", tensors, meta)[0].config.relational.free_motion == "none"


def test_with_the_rule_when_predicting_the_network_trains_as_alone(pair_law_data):
    """``predict``: training (train mode) makes exactly the network-only model's updates; when the model predicts
    (eval mode) the rule takes the free pucks, so on free flight it beats the same weights without the rule."""
    (x, y), (x_test, y_test) = pair_law_data
    trained = {}
    for mode in ("none", "predict"):
        torch.manual_seed(0)
        config = ModelConfig(kind="relational", relational=RelationalConfig(width=16, free_motion=mode))
        trained[mode] = _train(build_predictor(config), x, y, steps=30)
    for name, weights in trained["none"].state_dict().items():
        assert torch.equal(weights, trained["predict"].state_dict()[name]), name
    network_alone, with_rule = _loss(trained["none"], x_test, y_test), _loss(trained["predict"], x_test, y_test)
    assert with_rule < 0.5 * network_alone  # these windows are free flight: the rule takes every puck
    assert _loss(trained["predict"].train(), x_test, y_test) == network_alone  # train mode: the network alone
