"""The predictor's shapes, its weighted loss, the baselines on constructed data, checkpoint checks."""

import numpy as np
import pytest
import torch

from physlearn.errors import InputError
from physlearn.models.baselines import constant_velocity, constant_velocity_step, infinite_inertia, random_frames
from physlearn.models.factory import CHECKPOINT_FORMAT, ModelConfig, checkpoint_tensors, model_from_checkpoint
from physlearn.models.lstm import WorldPredictor, weighted_loss
from physlearn.world.constants import DT, FREE_DAMPING
from physlearn.world.layout import POS, PUCKS, VEL, puck_view


def _free_motion(batch=16, frames=6, seed=0):
    """Frames of pucks moving freely under the world's damping: v *= 1 - dt c, then x += dt v."""
    rng = np.random.default_rng(seed)
    out = np.zeros((batch, frames, 22), dtype=np.float64)
    pucks = puck_view(out)
    pucks[:, 0, :, POS] = rng.uniform(1, 5, size=(batch, 4, 2))
    pucks[:, 0, :, VEL] = rng.uniform(-3, 3, size=(batch, 4, 2))
    for t in range(1, frames):
        pucks[:, t, :, VEL] = pucks[:, t - 1, :, VEL] * (1 - DT * FREE_DAMPING)
        pucks[:, t, :, POS] = pucks[:, t - 1, :, POS] + DT * pucks[:, t, :, VEL]
    return torch.from_numpy(out)


def test_shapes_and_kinds():
    for kind in ("additive", "direct"):
        model = WorldPredictor(ModelConfig(kind=kind, hidden=7))
        assert model(torch.zeros(3, 5, 22)).shape == (3, 16)
    assert WorldPredictor(ModelConfig()).lstm.hidden_size == 22


def test_weighted_loss_by_hand():
    pred = torch.zeros(1, 16)
    target = torch.zeros(1, 16)
    target.view(1, 4, 4)[0, :, 0] = 2.0  # x off by 2 for every puck -> 4
    target.view(1, 4, 4)[0, 1, 3] = 4.0  # vy of one puck off by 4 -> 16 / 4 pucks = 4
    weights = torch.tensor([0.1, 0.2, 0.3, 0.4])
    assert float(weighted_loss(pred, target, weights)) == pytest.approx(0.1 * 4 + 0.4 * 4)


def test_additive_zero_init_is_the_infinite_inertia_baseline():
    frames = _free_motion()
    x, y = frames[:, :5].float(), frames[:, 5, PUCKS].float()
    model = WorldPredictor(ModelConfig(kind="additive", zero_init_output=True))
    w = torch.tensor([0.25, 0.25, 0.25, 0.25])
    torch.testing.assert_close(model(x), infinite_inertia(x))
    with torch.no_grad():
        assert float(weighted_loss(model(x), y, w)) == pytest.approx(float(weighted_loss(infinite_inertia(x), y, w)))
    direct = WorldPredictor(ModelConfig(kind="direct", zero_init_output=True))
    assert float(direct(x).detach().abs().max()) == 0.0


def test_baselines_on_constructed_data():
    frames = _free_motion()
    x, y = frames[:, :5], frames[:, 5, PUCKS]
    w = torch.tensor([0.1, 0.2, 0.3, 0.4], dtype=torch.float64)
    # Constant velocity with the world's damping is exact on free motion.
    assert float(weighted_loss(constant_velocity(x), y, w)) < 1e-20
    # Infinite inertia misses by exactly one frame of motion.
    last = puck_view(x[:, -1])
    step = constant_velocity_step(last) - last
    expected = (step**2).mean(dim=1) @ w
    assert float(weighted_loss(infinite_inertia(x), y, w)) == pytest.approx(float(expected.mean()))
    # Random: another trial's frame at the same time, never the same trial.
    data = np.zeros((5, 10, 22))
    data[..., PUCKS] = np.arange(5)[:, None, None]
    guess = random_frames(data, np.arange(5), np.full(5, 7), np.random.default_rng(0))
    assert (guess[:, 0] != np.arange(5)).all()


def test_checkpoint_of_another_architecture_is_refused():
    model = WorldPredictor(ModelConfig(hidden=8))
    tensors = checkpoint_tensors(model, torch.full((4,), 0.25))
    meta = {"format": CHECKPOINT_FORMAT, "model": {"kind": "additive", "hidden": 22, "zero_init_output": False}}
    with pytest.raises(InputError, match="do not fit") as err:
        model_from_checkpoint("x.pt", tensors, meta)
    assert str(err.value).startswith("x.pt:") and "\n" not in str(err.value)
    with pytest.raises(InputError, match="not a world predictor"):
        model_from_checkpoint("x.pt", tensors, {"format": "physlearn.rqn"})
    meta["model"]["hidden"] = 8
    loaded, weights = model_from_checkpoint("x.pt", tensors, meta)
    assert loaded.lstm.hidden_size == 8 and weights.shape == (4,)
