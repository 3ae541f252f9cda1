"""Windowed samples index the trial tensor correctly; loss weights follow Table 3.1's recipe."""

import numpy as np

from physlearn.data.windows import WindowedSamples, element_stds, loss_weights
from physlearn.world.layout import PUCKS, puck_view


def test_windows_index_the_right_frames():
    n, t = 3, 12
    frames = np.zeros((n, t, 22), dtype=np.float32)
    frames[..., 0] = np.arange(n)[:, None]  # trial id in cursor_x
    frames[..., 1] = np.arange(t)[None, :]  # frame id in cursor_y
    frames[..., PUCKS] = (100 * np.arange(n)[:, None, None] + np.arange(t)[None, :, None]).astype(np.float32)
    samples = WindowedSamples(frames)
    assert len(samples) == n * (t - 5)
    index = np.arange(len(samples))
    x, y = samples.batch(index)
    trial, start = samples.locate(index)
    assert x.shape == (len(index), 5, 22) and y.shape == (len(index), 16)
    assert (x[:, :, 0] == trial[:, None]).all()
    assert (x[:, :, 1] == start[:, None] + np.arange(5)).all()
    assert (y == (100 * trial + start + 5)[:, None]).all()
    # The last window of each trial ends on its last frame; none crosses into the next trial.
    assert start.max() == t - 6
    assert not np.shares_memory(x, frames)


def test_epoch_order_is_a_permutation_or_a_sample():
    samples = WindowedSamples(np.zeros((2, 20, 22), dtype=np.float32))
    rng = np.random.default_rng(0)
    assert sorted(samples.epoch_order(rng)) == list(range(30))
    part = samples.epoch_order(rng, 7)
    assert len(part) == 7 and len(set(part)) == 7


def test_loss_weights_on_a_known_array():
    frames = np.zeros((2, 50, 22))
    pucks = puck_view(frames)
    rng = np.random.default_rng(0)
    # Per element, the four pucks get stds scale * (1, 2, 3, 4) -> mean std scale * 2.5.
    scales = np.array([1.0, 2.0, 3.0, 4.0])
    noise = rng.normal(size=(2, 50, 4, 4))
    noise = (noise - noise.reshape(-1, 4, 4).mean(0)) / noise.reshape(-1, 4, 4).std(0)
    pucks[:] = noise * (np.arange(1, 5)[:, None] * scales[None, :])
    np.testing.assert_allclose(element_stds(frames), 2.5 * scales)
    np.testing.assert_allclose(loss_weights(frames), scales / scales.sum())
