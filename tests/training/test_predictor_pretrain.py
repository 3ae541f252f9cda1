"""Pre-training: checkpoints with test loss and loss weights; resume continues the counters."""

import json

import numpy as np
import pytest

from physlearn.data.generate import DataConfig, generate
from physlearn.data.shards import load_trials
from physlearn.data.windows import loss_weights
from physlearn.errors import InputError
from physlearn.runs import Run, load_checkpoint
from physlearn.training.predictor import PretrainConfig, pretrain


@pytest.fixture(scope="module")
def tiny_sets(tmp_path_factory):
    root = tmp_path_factory.mktemp("sets")
    for name, seed in (("train", 1), ("test", 2)):
        generate(DataConfig(name=name, trials=4, frames_per_trial=60, trials_per_shard=2, interactive_fraction=0.5, seed=seed, workers=0), root / name, progress=False)
    return root


def _config(root, run, **kw):
    values = dict(run_dir=str(run), train_data=str(root / "train"), test_data=str(root / "test"), batch_size=50, epoch_samples=100, checkpoint_every=2)
    return PretrainConfig(**{**values, **kw})


def test_checkpoints_and_resume_continue_counters(tiny_sets, tmp_path):
    run = tmp_path / "run"
    first = pretrain(_config(tiny_sets, run, epochs=2), progress=False)
    assert first["epochs"] == 2 and first["steps"] == 4
    tensors, meta = load_checkpoint(run / "checkpoints" / "epoch_0002.pt")
    assert meta["epoch"] == 2 and meta["step"] == 4 and np.isfinite(meta["test_loss"])
    np.testing.assert_allclose(tensors["loss_weights"].numpy(), loss_weights(load_trials(tiny_sets / "train").frames), rtol=1e-6)
    second = pretrain(_config(tiny_sets, run, epochs=3), resume=True, progress=False)
    assert second["epochs"] == 3 and second["steps"] == 6
    _, meta = load_checkpoint(Run(run).latest_checkpoint())
    assert meta["epoch"] == 3 and meta["step"] == 6
    again = pretrain(_config(tiny_sets, run, epochs=2), resume=True, progress=False)
    assert again["epochs"] == 3 and again["steps"] == 6 and again["checkpoint"].endswith("epoch_0003.pt")
    steps = [line["step"] for line in Run(run).read_metrics()]
    assert steps == [2, 4, 6]
    assert (run / "config.yaml").exists()
    # A straight run of three epochs ends where the broken one did.
    straight = pretrain(_config(tiny_sets, tmp_path / "straight", epochs=3), progress=False)
    assert straight["test_loss"] == pytest.approx(second["test_loss"], rel=1e-5)


def test_resume_needs_a_checkpoint_and_the_same_model(tiny_sets, tmp_path):
    with pytest.raises(InputError, match="no checkpoint"):
        pretrain(_config(tiny_sets, tmp_path / "empty", epochs=1), resume=True, progress=False)
    pretrain(_config(tiny_sets, tmp_path / "r", epochs=2), progress=False)
    config = _config(tiny_sets, tmp_path / "r", epochs=3)
    config.model.hidden = 5
    with pytest.raises(InputError, match="trained with model"):
        pretrain(config, resume=True, progress=False)


def test_a_stop_request_checkpoints_and_resume_finishes(tiny_sets, tmp_path, monkeypatch):
    import contextlib

    import physlearn.training.predictor as training

    class StopAfter:
        """Truthy from the 10th check on (4 checks per epoch of 2 steps): a Ctrl-C in the third epoch."""

        def __init__(self):
            self.checks = 0

        def __bool__(self):
            self.checks += 1
            return self.checks >= 10

    monkeypatch.setattr(training, "graceful_stop", lambda: contextlib.nullcontext(StopAfter()))
    run = tmp_path / "stop"
    result = pretrain(_config(tiny_sets, run, epochs=5, checkpoint_every=10), progress=False)
    assert result["stopped"] and result["epochs"] == 2
    _, meta = load_checkpoint(Run(run).latest_checkpoint())
    assert meta["epoch"] == 2
    monkeypatch.undo()
    final = pretrain(_config(tiny_sets, run, epochs=5, checkpoint_every=10), resume=True, progress=False)
    assert final["epochs"] == 5 and not final["stopped"]
