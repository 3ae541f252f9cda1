"""Pre-training: checkpoints with test loss and loss weights; resume continues the counters."""

import numpy as np
import pytest
import torch

from physlearn.data.generate import DataConfig, generate
from physlearn.data.shards import load_trials
from physlearn.data.windows import loss_weights
from physlearn.errors import InputError
from physlearn.runs import Run, load_checkpoint
from physlearn.training.pretrain_predictor import PretrainConfig, pretrain


@pytest.fixture(scope="module")
def tiny_sets(tmp_path_factory):
    root = tmp_path_factory.mktemp("sets")
    for name, seed in (("train", 1), ("test", 2)):
        generate(
            DataConfig(
                name=name,
                trials=4,
                frames_per_trial=60,
                trials_per_shard=2,
                interactive_fraction=0.5,
                seed=seed,
                workers=0,
            ),
            root / name,
            progress=False,
        )
    return root


def _config(root, run, **kw):
    values = dict(
        run_dir=str(run),
        train_data=str(root / "train"),
        test_data=str(root / "test"),
        batch_size=50,
        epoch_samples=100,
        checkpoint_every=2,
    )
    return PretrainConfig(**{**values, **kw})


def test_checkpoints_and_resume_continue_counters(tiny_sets, tmp_path):
    run = tmp_path / "run"
    first = pretrain(_config(tiny_sets, run, epochs=2), progress=False)
    assert first["epochs"] == 2 and first["steps"] == 4
    tensors, meta = load_checkpoint(run / "checkpoints" / "epoch_0002.pt")
    assert meta["epoch"] == 2 and meta["step"] == 4 and np.isfinite(meta["test_loss"])
    np.testing.assert_allclose(
        tensors["loss_weights"].numpy(), loss_weights(load_trials(tiny_sets / "train").frames), rtol=1e-6
    )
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

    import physlearn.training.pretrain_predictor as training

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


def _weights(path):
    tensors, _ = load_checkpoint(path)
    return tensors["model"], tensors["optimizer"]["state"]


def _assert_identical(a, b):
    (model_a, opt_a), (model_b, opt_b) = a, b
    assert model_a.keys() == model_b.keys()
    for key in model_a:
        assert torch.equal(model_a[key], model_b[key]), key
    for key in opt_a:
        for name in ("exp_avg", "exp_avg_sq", "step"):
            assert torch.equal(opt_a[key][name], opt_b[key][name]), (key, name)


def test_a_stop_within_an_epoch_resumes_to_bit_identical_weights(tiny_sets, tmp_path, monkeypatch):
    import contextlib

    import physlearn.training.pretrain_predictor as training

    class StopAt:
        """Truthy from the given check on: checks are the epoch loop's test plus one per step."""

        def __init__(self, at):
            self.checks, self.at = 0, at

        def __bool__(self):
            self.checks += 1
            return self.checks >= self.at

    kw = dict(epochs=2, batch_size=5, epoch_samples=60, checkpoint_every=1, checkpoint_steps=4)  # 12 steps per epoch
    straight = pretrain(_config(tiny_sets, tmp_path / "straight", **kw), progress=False)
    for at in (3, 7, 20):  # in the first epoch before and after an interval checkpoint, and in the second epoch
        run = tmp_path / f"broken_{at}"
        monkeypatch.setattr(training, "graceful_stop", lambda at=at: contextlib.nullcontext(StopAt(at)))
        stopped = pretrain(_config(tiny_sets, run, **kw), progress=False)
        monkeypatch.undo()
        assert stopped["stopped"] and stopped["checkpoint"].endswith("latest.pt")
        _, meta = load_checkpoint(run / "checkpoints" / "latest.pt")
        assert meta["within_epoch"]["steps"] == stopped["steps"] - 12 * meta["epoch"] > 0
        final = pretrain(_config(tiny_sets, run, **kw), resume=True, progress=False)
        assert final["steps"] == straight["steps"] == 24 and final["test_loss"] == straight["test_loss"]
        _assert_identical(
            _weights(run / "checkpoints" / "epoch_0002.pt"),
            _weights(tmp_path / "straight" / "checkpoints" / "epoch_0002.pt"),
        )
        assert [m["step"] for m in Run(run).read_metrics()] == [12, 24]


def test_a_second_run_into_a_finished_directory_is_refused(tiny_sets, tmp_path):
    run = tmp_path / "run"
    pretrain(_config(tiny_sets, run, epochs=1), progress=False)
    before = (run / "checkpoints" / "epoch_0001.pt").read_bytes()
    with pytest.raises(InputError, match="already holds a run"):
        pretrain(_config(tiny_sets, run, epochs=3), progress=False)
    assert (run / "checkpoints" / "epoch_0001.pt").read_bytes() == before
    config = _config(tiny_sets, run, epochs=2)
    config.model.hidden = 5
    with pytest.raises(InputError, match="trained with model"):
        pretrain(config, resume=True, progress=False)
    assert "hidden: 5" not in (run / "config.yaml").read_text()  # the refused config never replaced the run's
    again = pretrain(_config(tiny_sets, run, epochs=2, checkpoint_every=2), progress=False, overwrite=True)
    assert again["epochs"] == 2 and sorted(p.name for p in (run / "checkpoints").glob("*.pt")) == [
        "epoch_0002.pt",
        "latest.pt",
    ]
