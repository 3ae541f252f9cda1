"""Pre-training the world predictor on a trial set (dissertation sections 3.3 and 6.2).

Each epoch visits the training windows in a fresh random order (or ``epoch_samples`` of them),
in minibatches of ``batch_size`` (the dissertation's 20), with Adam. After every epoch the loss on a
fixed sample of test windows is logged (``predictor/train_loss``, ``predictor/test_loss``,
``perf/samples_per_s``); every ``checkpoint_every`` epochs a checkpoint ``epoch_XXXX`` is
written with its test loss. Within an epoch, ``checkpoint_steps`` writes ``latest`` every that many
steps (and a stop request writes it at once), recording how far into the epoch it is, so an epoch
cut short (the first epoch of the full protocol is ~86k steps) is not lost. ``resume`` continues from
the run's latest checkpoint: model, optimizer, epoch, the step within the epoch and the epoch's
running loss. The epoch's order is drawn from ``(seed, epoch)``, so a resumed run visits the same
samples in the same order as a run without the break, and ends with the same weights bit for bit.

A setup-conditioned model (``model.relational.conditioned``, docs/conditioned.md) trains with each window's z set
from its trial's true setup (the manifest lists them), except on a ``prior_share`` of the trials, drawn once from
the seed, whose z is the prior mean: there it learns to predict an unknown world. Its test loss is with z true.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from physlearn.config import BUDGET_MAX_EPOCHS, BUDGET_MAX_SAMPLES, config_from_dict, config_to_dict, option
from physlearn.data.shards import load_trials
from physlearn.data.windows import WindowedSamples, loss_weights
from physlearn.devices import DEVICES, resolve_device, set_learner_threads
from physlearn.errors import InputError
from physlearn.models.factory import (
    CHECKPOINT_FORMAT,
    ModelConfig,
    Predictor,
    build_predictor,
    checkpoint_tensors,
    model_from_checkpoint,
)
from physlearn.models.lstm import weighted_loss
from physlearn.models.oracle import trial_setups
from physlearn.models.world_latent import prior_mean, setup_latents
from physlearn.progress import ProgressBar
from physlearn.runs import graceful_stop, load_checkpoint, prepare_run


@dataclass
class PretrainConfig:
    """Predictor pre-training."""

    run_dir: str = option("runs/predictor", "run directory (config, metrics, TensorBoard, checkpoints)")
    train_data: str = option("data/train", "training set directory (from `physlearn data generate`)")
    test_data: str = option("data/test", "test set directory")
    model: ModelConfig = option(ModelConfig(), "the predictor's architecture")
    lr: float = option(1e-4, "Adam learning rate", min=0.0)
    lr_schedule: str = option(
        "constant",
        "constant: lr throughout; cosine: lr decays along a half cosine to 0 at the last epoch",
        choices=("constant", "cosine"),
    )
    epochs: int = option(50, "epochs to train (in total, counting those before a resume)", min=1, max=BUDGET_MAX_EPOCHS)
    batch_size: int = option(20, "minibatch size (the dissertation's 20)", min=1, max=65536)
    epoch_samples: int = option(
        0, "training windows per epoch, drawn without replacement; 0: all of them", min=0, max=BUDGET_MAX_SAMPLES
    )
    test_samples: int = option(20000, "test windows (a fixed random sample) scored after each epoch; 0: all", min=0)
    checkpoint_every: int = option(10, "write a checkpoint every this many epochs (and after the last)", min=1)
    checkpoint_steps: int = option(
        5000, "also write `latest` every this many steps within an epoch; 0: only at epoch ends", min=0
    )
    prior_share: float = option(
        0.2,
        "conditioned models (model.relational.conditioned): share of training trials whose z is the prior mean "
        "instead of the trial's true setup, so the model also predicts when the world is unknown",
        min=0.0,
        max=1.0,
    )
    seed: int = option(0, "seed of initialisation and sample order", min=0, max=2**32 - 1)
    threads: int = option(1, "torch threads (at most physlearn.config.MAX_THREADS, like every threads key)", min=1)
    device: str = option("auto", "where it trains: auto (the GPU if torch sees one), cpu or cuda", choices=DEVICES)


#: The newest checkpoint is also written under this name (``checkpoints/latest.pt``).
LATEST = "latest"
#: The random stream (beside the seed) that draws which training trials get the prior-mean z.
PRIOR_SHARE_STREAM = 19
#: Training windows the model's input/output normalisers are fitted on (relational kind).
NORMALISATION_SAMPLES = 50_000


def _epoch_rng(seed: int, epoch: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence([seed, epoch]))


def conditioned(model: Predictor) -> bool:
    """Whether ``model`` reads a world latent z (a setup-conditioned relational model)."""
    return bool(getattr(model, "conditioned", False))


def predict_batch(
    model: Predictor, samples: WindowedSamples, index: np.ndarray, latents: np.ndarray | None, device: torch.device
) -> tuple[torch.Tensor, torch.Tensor]:
    """The model's predictions and the targets (B, 16) of the samples ``index``, each window given its trial's z
    from ``latents`` (trials, 10) where the model is conditioned and ``latents`` given (else the model's world)."""
    x, y = samples.batch(index)
    inputs = torch.from_numpy(x).to(device)
    if latents is not None and conditioned(model):
        trial, _ = samples.locate(index)
        pred = model(inputs, torch.from_numpy(latents[trial]).to(device))
    else:
        pred = model(inputs)
    return pred, torch.from_numpy(y).to(device)


def evaluate_loss(
    model: Predictor,
    samples: WindowedSamples,
    index: np.ndarray,
    weights: torch.Tensor,
    batch: int = 4096,
    latents: np.ndarray | None = None,
) -> float:
    """Mean weighted loss of ``model`` over the samples ``index`` (on the device ``model`` is on); ``latents``
    (trials, 10): each trial's z for a conditioned model."""
    device = next(model.parameters()).device
    weights = weights.to(device)
    total = 0.0
    model.eval()
    with torch.no_grad():
        for k in range(0, len(index), batch):
            pred, y = predict_batch(model, samples, index[k : k + batch], latents, device)
            total += float(weighted_loss(pred, y, weights, reduce=False).sum())
    model.train()
    return total / max(1, len(index))


def train_epoch(
    model: Predictor,
    optimizer: torch.optim.Optimizer,
    samples: WindowedSamples,
    order: np.ndarray,
    batch_size: int,
    weights: torch.Tensor,
    stop=None,
    on_step: Callable[[int, float, int], None] | None = None,
    first_step: int = 0,
    lr_at: Callable[[int], float] | None = None,
    latents: np.ndarray | None = None,
) -> tuple[float, int, int]:
    """One pass over ``samples`` in the given ``order``, in minibatches; returns (summed loss, samples, steps).

    The one predictor trainer: pre-training and the Figure 6.3 protocol's continued training both run it. The pass
    starts at minibatch ``first_step`` (a resumed epoch); ``lr_at(n)``, if given, sets the learning rate before the
    pass's n-th update (a schedule); ``on_step(steps, loss_sum, samples)`` is called after every update with the
    pass's totals so far (a progress bar, a checkpoint within the epoch); ``stop`` (a flag) ends the pass early.
    Batches go to the device the model is on. ``latents`` (trials, 10): each trial's z for a conditioned model.
    """
    device = next(model.parameters()).device
    running, seen, steps = 0.0, 0, 0
    for k in range(first_step * batch_size, len(order), batch_size):
        if lr_at is not None:
            for group in optimizer.param_groups:
                group["lr"] = lr_at(steps)
        index = order[k : k + batch_size]
        loss = weighted_loss(*predict_batch(model, samples, index, latents, device), weights)
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()
        steps += 1
        running += float(loss.detach()) * len(index)
        seen += len(index)
        if on_step is not None:
            on_step(steps, running, seen)
        if stop:
            break
    return running, seen, steps


def pretrain(
    config: PretrainConfig, resume: bool = False, progress: bool = True, overwrite: bool = False
) -> dict[str, Any]:
    """Train; returns a summary (epochs done, steps, last test loss, checkpoint path, whether stopped)."""
    device = resolve_device(config.device)  # a GPU asked for where there is none: bad input before anything runs
    train = load_trials(config.train_data)
    test = load_trials(config.test_data)
    run, latest = prepare_run(config, resume, overwrite)
    try:
        return _pretrain(config, run, latest, train, test, progress, device)
    finally:
        run.close()


def _pretrain(config: PretrainConfig, run, latest, train, test, progress: bool, device: torch.device) -> dict[str, Any]:
    set_learner_threads(config.threads)
    start_epoch, step, epoch_step = 0, 0, 0
    running, seen = 0.0, 0
    train_samples = WindowedSamples(train.frames)
    test_samples = WindowedSamples(test.frames)
    test_index = np.sort(test_samples.epoch_order(np.random.default_rng(config.seed), config.test_samples))

    train_latents, test_latents = training_latents(config, train, test)
    torch.manual_seed(config.seed)
    model = build_predictor(config.model)
    weights = torch.tensor(loss_weights(train.frames), dtype=torch.float32)
    fit_x, fit_y = train_samples.batch(
        np.sort(train_samples.epoch_order(np.random.default_rng(config.seed), NORMALISATION_SAMPLES))
    )
    model.fit_normalisation(torch.from_numpy(fit_x), torch.from_numpy(fit_y))
    model, weights = model.to(device), weights.to(device)
    optimizer = torch.optim.Adam(model.parameters(), lr=config.lr)
    if latest is not None:
        tensors, meta = load_checkpoint(latest)
        model, weights = model_from_checkpoint(str(latest), tensors, meta)
        saved = config_from_dict(ModelConfig, meta["model"])
        if saved != config.model:
            raise InputError(
                str(latest),
                f"was trained with model {config_to_dict(saved)}, the config asks for {config_to_dict(config.model)}",
            )
        model, weights = model.to(device), weights.to(device)
        optimizer = torch.optim.Adam(model.parameters(), lr=config.lr)
        if "optimizer" in tensors:
            optimizer.load_state_dict(tensors["optimizer"])
            for group in optimizer.param_groups:
                group["lr"] = config.lr
        start_epoch, step = _counter(meta, "epoch", latest), _counter(meta, "step", latest)
        within = meta.get("within_epoch") or {}
        epoch_step, running, seen = (
            _counter(within, "steps", latest),
            float(within.get("loss_sum", 0.0)),
            _counter(within, "samples", latest),
        )
        if start_epoch >= config.epochs:
            saved_loss = meta.get("test_loss")
            test_loss = float(saved_loss) if isinstance(saved_loss, (int, float)) else float("nan")
            return {
                "epochs": start_epoch,
                "steps": step,
                "test_loss": test_loss,
                "checkpoint": str(latest),
                "stopped": False,
            }
    run.begin()  # every input is valid: the run directory is now this run's

    saved_at = {"step": step}

    def checkpoint(epoch: int, test_loss: float, within: dict | None = None) -> Path:
        """``latest`` always; ``epoch_XXXX`` too at an epoch's end (``within`` None)."""
        saved_at["step"] = step
        meta = {
            "format": CHECKPOINT_FORMAT,
            "version": 1,
            "model": config_to_dict(config.model),
            "config": config_to_dict(config),
            "epoch": epoch,
            "step": step,
            "within_epoch": within,
            "lr": config.lr,
            "batch_size": config.batch_size,
            "test_loss": test_loss if math.isfinite(test_loss) else None,  # none yet within the first epoch
            "loss_weights": weights.tolist(),
            "train_data": {"dir": str(train.directory), "name": train.manifest.get("name"), "trials": train.n_trials},
            "test_data": {"dir": str(test.directory), "name": test.manifest.get("name"), "trials": test.n_trials},
        }
        tensors = checkpoint_tensors(model, weights, optimizer)
        path = run.save_checkpoint(LATEST, tensors, meta)  # a fixed name for the next stage's config
        return path if within is not None else run.save_checkpoint(f"epoch_{epoch:04d}", tensors, meta)

    per_epoch = (
        config.epoch_samples
        if config.epoch_samples and config.epoch_samples < len(train_samples)
        else len(train_samples)
    )
    steps_per_epoch = -(-per_epoch // config.batch_size)
    bar = ProgressBar(
        (config.epochs - start_epoch) * steps_per_epoch - epoch_step,
        f"pretrain {config.model.kind} lr={config.lr:g}",
        "step",
        enabled=progress,
    )
    test_loss = float("nan")
    last_path = None
    epoch = start_epoch
    with graceful_stop() as stop:
        while epoch < config.epochs and not stop:
            order = train_samples.epoch_order(_epoch_rng(config.seed, epoch), config.epoch_samples)
            t0 = time.perf_counter()
            first_step, step_at_start, kept_loss, kept_samples = epoch_step, step, running, seen
            last_minibatch = -(-len(order) // config.batch_size) - first_step

            def cosine(n: int) -> float:
                return (
                    0.5
                    * config.lr
                    * (1.0 + math.cos(math.pi * (step_at_start + n) / (config.epochs * steps_per_epoch)))
                )

            def on_step(n: int, loss_sum: float, samples: int) -> None:
                nonlocal step, epoch_step, running, seen, last_path
                step, epoch_step = step_at_start + n, first_step + n
                running, seen = kept_loss + loss_sum, kept_samples + samples
                bar.advance()
                if (
                    config.checkpoint_steps
                    and epoch_step % config.checkpoint_steps == 0
                    and n < last_minibatch
                    and not stop
                ):
                    last_path = checkpoint(
                        epoch, test_loss, {"steps": epoch_step, "loss_sum": running, "samples": seen}
                    )

            lr_at = cosine if config.lr_schedule == "cosine" else None
            train_epoch(
                model,
                optimizer,
                train_samples,
                order,
                config.batch_size,
                weights,
                stop,
                on_step,
                first_step,
                lr_at,
                train_latents,
            )
            if stop:
                # The epoch is incomplete: save where it stands, so a resume finishes it exactly.
                last_path = checkpoint(epoch, test_loss, {"steps": epoch_step, "loss_sum": running, "samples": seen})
                break
            elapsed = time.perf_counter() - t0
            epoch += 1
            test_loss = evaluate_loss(model, test_samples, test_index, weights, latents=test_latents)
            run.log(
                step,
                {
                    "predictor/train_loss": running / max(1, seen),
                    "predictor/test_loss": test_loss,
                    "predictor/epoch": epoch,
                    "perf/samples_per_s": seen / elapsed,
                },
            )
            bar.advance(0, epoch=epoch, test_loss=f"{test_loss:.4f}")
            epoch_step, running, seen = 0, 0.0, 0
            if epoch % config.checkpoint_every == 0 or epoch == config.epochs:
                last_path = checkpoint(epoch, test_loss)
            elif config.checkpoint_steps:
                last_path = checkpoint(epoch, test_loss, {"steps": 0, "loss_sum": 0.0, "samples": 0})
    bar.close()
    if stop and saved_at["step"] != step:
        # Stopped between epochs, after one that wrote no checkpoint: save it before leaving.
        last_path = checkpoint(epoch, test_loss, {"steps": 0, "loss_sum": 0.0, "samples": 0})
    return {
        "epochs": epoch,
        "steps": step,
        "test_loss": test_loss,
        "checkpoint": str(last_path) if last_path else None,
        "stopped": bool(stop),
    }


def training_latents(config: PretrainConfig, train, test) -> tuple[np.ndarray | None, np.ndarray | None]:
    """Each training trial's z (its true setup's, or the prior mean for a ``prior_share`` of the trials drawn from
    the seed) and each test trial's true z; both None for a model that is not conditioned.

    A conditioned model needs every trial's setup, which the sets' manifests list (``data generate`` writes them).
    """
    if not (config.model.kind == "relational" and config.model.relational.conditioned):
        return None, None
    latents = []
    for trials in (train, test):
        setups = trial_setups(trials)
        if setups is None:
            raise InputError(
                str(trials.directory),
                "the manifest lists no per-trial setups, which a conditioned model trains on (regenerate the set "
                "with `physlearn data generate`)",
            )
        latents.append(setup_latents(setups))
    train_latents, test_latents = latents
    rng = np.random.default_rng(np.random.SeedSequence([config.seed, PRIOR_SHARE_STREAM]))
    unknown = rng.random(len(train_latents))
    train_latents[unknown < config.prior_share] = prior_mean()
    return train_latents, test_latents


def _counter(meta: dict, key: str, path: Path) -> int:
    """A non-negative integer counter of a checkpoint's metadata; anything else is a damaged checkpoint."""
    value = meta.get(key, 0)
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise InputError(str(path), f"checkpoint metadata {key!r} must be a non-negative integer, got {value!r}")
    return value
