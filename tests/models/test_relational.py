"""The relational predictor: shapes, selection by kind, checkpoint round trip, and that it learns a
pair force law from simulated data (better than the LSTM at the same steps, and tied to which pair)."""

import numpy as np
import pytest
import torch

from physlearn.config import config_to_dict
from physlearn.data.windows import INPUT_FRAMES, WindowedSamples
from physlearn.errors import InputError
from physlearn.models.baselines import constant_velocity
from physlearn.models.predictor import (
    CHECKPOINT_FORMAT,
    ModelConfig,
    WorldPredictor,
    build_predictor,
    checkpoint_tensors,
    model_from_checkpoint,
    weighted_loss,
)
from physlearn.models.relational import (
    EDGE_FEATURES,
    EDGES,
    NODE_FEATURES,
    RelationalConfig,
    RelationalPredictor,
    edge_features,
    node_features,
    pair_geometry,
)
from physlearn.world.constants import CENTRE_X_MAX, CENTRE_X_MIN, CENTRE_Y_MAX, CENTRE_Y_MIN, PUCK_RADIUS
from physlearn.world.cursor import Action
from physlearn.world.layout import puck_view
from physlearn.world.setups import WorldSetup
from physlearn.world.simulator import BatchedWorlds
from physlearn.world.start_states import sample_starts

WEIGHTS = torch.full((4,), 0.25)
#: Margin (m) by which the pucks of a kept window stay clear of contacts.
CLEARANCE = 0.05
#: Only pucks A and B attract (G = 3): a world whose law depends on which pair it is.
PAIR_LAW = WorldSetup.parse([3, 0, 0, 0, 0, 0, "same"])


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
    return _train(build_predictor(ModelConfig(kind="relational", relational=RelationalConfig(width=32))), x, y)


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
    """With a zero node function and no learned forces, the model moves each puck on at its velocity."""
    model = build_predictor(ModelConfig(kind="relational", zero_init_output=True))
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
    from physlearn.evaluation.predictor import load_predictor
    from physlearn.training.predictor import PretrainConfig, pretrain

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
