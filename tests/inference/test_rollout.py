"""The setups-last rollout is the model's free step: the same world step, laid out for thousands of setups."""

import numpy as np
import torch

from physlearn.data.windows import INPUT_FRAMES
from physlearn.inference.rollout import SetupRollout
from physlearn.models.config import ModelConfig
from physlearn.models.factory import build_predictor
from physlearn.models.world_latent import all_latents
from physlearn.world.layout import PUCKS
from physlearn.world.start_states import sample_start


def test_the_rollout_takes_the_models_free_step_under_every_setup():
    torch.manual_seed(0)
    config = ModelConfig(kind="relational")
    config.relational.conditioned = True
    model = build_predictor(config)
    latents = torch.from_numpy(all_latents()[::37].copy())  # 99 setups: force and mass patterns mixed
    h = len(latents)
    rollout = SetupRollout(latents)
    rng = np.random.default_rng(0)
    for trial in range(20):  # start states as the world draws them, some pucks damped as once-held ones
        start = sample_start(rng)
        pucks = torch.from_numpy(np.concatenate([start.pos, start.vel], axis=1)).float()
        damped = torch.from_numpy(rng.random(4) < 0.5)
        frames = torch.zeros(h, INPUT_FRAMES, 22)
        frames[:, :, PUCKS] = pucks.reshape(-1)
        expected = model.free_step(frames, latents, damped.expand(h, -1)).reshape(h, 4, 4)
        pos, vel = rollout.step(*rollout.start(pucks), damped)
        got = torch.cat([pos, vel], dim=1).permute(2, 0, 1)  # (H, 4, 4)
        assert torch.allclose(got, expected, rtol=1e-6, atol=1e-6), trial
    # The setups' steps differ (their forces do), so the agreement is not one shared path.
    assert (got - got[0]).abs().max() > 1e-4
