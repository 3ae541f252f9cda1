"""The setup-conditioned predictor and world inference, on a tiny model trained briefly once for the module.

The inference tests use the default likelihood (free-motion windows by the model's free step with z's pair forces),
which the network does not enter: they test z's pathway and the inference, not what the network learned; a model
this small does not yet beat the prior mean through its network (docs/conditioned.md measures that at scale).

Margins were measured on this fixture (the free step's loss: 2.3e-14 with z true, 6.1e-5 with the prior mean, on the
Box2D-ported world; the gradient signs and the observer's p(true) were all right) and are asserted with room.
"""

import json

import numpy as np
import pytest
import torch

from physlearn.cli.main import main
from physlearn.data.generate import DataConfig, generate
from physlearn.data.shards import load_trials
from physlearn.data.windows import INPUT_FRAMES, WindowedSamples
from physlearn.evaluation.identification import identify_trial
from physlearn.evaluation.predictor_table import load_predictor
from physlearn.inference.config import InferenceConfig
from physlearn.inference.factory import build_inference
from physlearn.inference.learned_observer import LearnedObserver
from physlearn.inference.measures import headroom
from physlearn.models.factory import ModelConfig, build_predictor, checkpoint_tensors, model_from_checkpoint
from physlearn.models.lstm import weighted_loss
from physlearn.models.oracle import trial_setups
from physlearn.models.relational import RelationalConfig, contact_gate
from physlearn.models.world_latent import FORCES, all_latents, prior_mean, setup_latent, setup_latents
from physlearn.observer.hypotheses import full_space
from physlearn.training.pretrain_predictor import PretrainConfig, pretrain
from physlearn.world.layout import held_so_far
from physlearn.world.setups import WorldSetup

#: A held-out world where every puck feels a force, so the forces' ratios show every mass.
HELD_OUT = [3, -3, 3, -3, 3, -3, "B"]


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    root = tmp_path_factory.mktemp("conditioned")
    sets = {
        "train": DataConfig(name="train", trials=60, frames_per_trial=300, no_force_fraction=0.1, seed=1, workers=0),
        "test": DataConfig(name="test", trials=6, frames_per_trial=300, no_force_fraction=0.0, seed=2, workers=0),
        "world": DataConfig(name="world", trials=2, frames_per_trial=600, setup=HELD_OUT, seed=3, workers=0),
    }
    for name, config in sets.items():
        config.trials_per_shard = config.trials
        config.interactive_fraction = 0.0 if name == "world" else 0.3
        generate(config, root / name, progress=False)
    model = ModelConfig(
        kind="relational",
        zero_init_output=True,
        relational=RelationalConfig(width=24, free_motion="predict", conditioned=True),
    )
    config = PretrainConfig(
        run_dir=str(root / "run"),
        train_data=str(root / "train"),
        test_data=str(root / "test"),
        model=model,
        lr=3e-3,
        epochs=1,
        batch_size=64,
        epoch_samples=3000,
        test_samples=2000,
    )
    result = pretrain(config, progress=False)
    return root, load_predictor(result["checkpoint"])


def test_old_checkpoints_load_unconditioned():
    """A checkpoint whose model config predates ``conditioned`` loads as the unconditioned model it was, and z
    changes nothing there."""
    model = build_predictor(ModelConfig(kind="relational", relational=RelationalConfig(width=8)))
    meta_model = {"kind": "relational", "hidden": 22, "zero_init_output": False, "relational": {"width": 8}}
    meta = {"format": "physlearn.predictor", "model": meta_model}
    loaded, _ = model_from_checkpoint("old.pt", checkpoint_tensors(model, torch.ones(4)), meta)
    assert not loaded.conditioned
    frames = torch.rand(3, 5, 22) + 1.0
    torch.testing.assert_close(loaded(frames), loaded(frames, torch.ones(10)))


def test_z_true_beats_the_prior_mean_on_held_out_worlds(trained):
    """On the held-out trials' free-motion windows the model's z pathway (its free step with z's pair forces) with
    z true beats the prior mean. A model this small is not better through its network: as it predicts (eval mode),
    its loss was 3.5e-5 with z true and 3.9e-5 with the prior mean on the free windows, and equal (margin 0.000) on
    all windows, where the contact windows dominate; at 20,000 samples the free windows' margin shrank to 3%.
    docs/conditioned.md ("The done-when margin") measures the whole model's margin at the pre-training budgets."""
    root, predictor = trained
    test = load_trials(root / "test")
    samples = WindowedSamples(test.frames)
    inputs, targets = samples.batch(np.arange(len(samples)))
    inputs, targets = torch.from_numpy(inputs), torch.from_numpy(targets)
    free = (contact_gate(inputs) == 0).all(dim=1)[:, 0]
    trial, start = samples.locate(np.arange(len(samples)))
    # a puck once held keeps the held damping (docs/world.md): the trial's history says which, at the last input
    damped = torch.from_numpy(np.stack([held_so_far(f) for f in test.frames])[trial, start + INPUT_FRAMES - 1])
    true = torch.from_numpy(setup_latents(trial_setups(test))[trial])
    losses = {}
    for name, z in (("true", true), ("prior", torch.from_numpy(prior_mean()))):
        with torch.no_grad():
            pred = predictor.model.free_step(inputs[free], z[free] if z.dim() == 2 else z, damped[free])
        losses[name] = float(weighted_loss(pred, targets[free], predictor.weights))
    print(f"free windows {int(free.sum())}: free step with z true {losses['true']:.3g}, prior {losses['prior']:.3g}")
    assert int(free.sum()) > 300 and losses["true"] < 0.1 * losses["prior"]


def test_gradient_z_gets_the_pair_forces_signs_right(trained):
    root, predictor = trained
    test = load_trials(root / "test")
    inference = build_inference(InferenceConfig(method="gradient"), predictor.model, predictor.weights)
    right, pairs = 0, 0
    for frames, setup in zip(test.frames, trial_setups(test), strict=True):
        inference.reset()
        inference.observe(frames)
        truth = setup_latent(setup)[FORCES]
        acting = truth != 0
        right += int((np.sign(inference.z[FORCES][acting]) == truth[acting]).sum())
        pairs += int(acting.sum())
    assert pairs >= 12 and right / pairs >= 0.9


def test_learned_observer_concentrates_on_the_true_setup(trained):
    root, predictor = trained
    world = load_trials(root / "world")
    observer = LearnedObserver(predictor.model, predictor.weights)
    observer.observe(world.frames[0])
    log_post = observer.log_probabilities()
    assert np.exp(log_post).sum() == pytest.approx(1.0, abs=1e-9)
    truth = WorldSetup.parse(HELD_OUT)
    p_true = float(np.exp(log_post[full_space().index(truth)]))
    assert p_true > 0.9
    assert observer.judgement().score(truth) == (1.0, True)
    np.testing.assert_allclose(observer.z, all_latents()[full_space().index(truth)], atol=0.05)


def test_identification_on_a_noise_free_world(trained, tmp_path):
    """The learned observer's z from a noise-free world leaves no regret and answers every question; the ideal
    headroom is the prior mixture's loss above the oracle's, and `predictor identify` writes it all."""
    root, predictor = trained
    world = load_trials(root / "world")
    truth = WorldSetup.parse(HELD_OUT)
    methods = {"observer": LearnedObserver(predictor.model, predictor.weights)}
    record = identify_trial(world.frames[0], truth, methods, predictor.model, predictor.weights, (30, 600), 300)
    last = record["methods"]["observer"]["600"]
    assert last["force_accuracy"] == 1.0 and last["mass_accuracy"] == 1.0
    assert abs(last["identification_regret"]) < 1e-3 * record["loss_z_true"]
    room = headroom(world.frames[0], truth, 20, predictor.weights, seed=0)
    assert room["headroom"] == pytest.approx(room["prior_mixture"] - room["oracle"]) and room["headroom"] > 0
    out = tmp_path / "identify"
    args = ["predictor", "identify", str(predictor.path), "--data", str(root / "world"), "--out", str(out)]
    options = ["--trials", "1", "--methods", "observer", "--frames", "30,600", "--headroom-windows", "5"]
    assert main([*args, *options]) == 0
    result = json.loads((out / "identification.json").read_text())
    assert result["summary"]["observer"]["force_accuracy"]["600"]["mean"] == 1.0
    assert result["by_play"]["passive"] == result["summary"] and "random" not in result["by_play"]
    assert result["people"]["force"]["passive"] == pytest.approx(0.611)
    assert (out / "judgements.png").stat().st_size > 0


@pytest.mark.parametrize(
    ("option", "value", "message"),
    [("--methods", "psychic", "psychic: choose from"), ("--frames", "30,x", "comma-separated whole numbers")],
)
def test_identify_bad_options_exit_2(trained, tmp_path, capsys, option, value, message):
    root, predictor = trained
    args = ["predictor", "identify", str(predictor.path), "--data", str(root / "world"), "--out", str(tmp_path / "o")]
    assert main([*args, option, value]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "o").exists()
