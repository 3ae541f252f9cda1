"""Table 6.1's rows for a setup-conditioned predictor: its test loss with z true, with z inferred from each trial's
first 240 frames, and with z at the prior mean (issue 19, item 4; docs/conditioned.md).

Each trial of the test set gets one z per row: its true setup's latent (the manifest lists the setups), the latent
a :mod:`physlearn.inference` method infers from the trial's first :data:`INFERENCE_FRAMES` frames (by default the
learned observer, the posterior mean over the 3,645 setups; it was the scaling study's row), or the prior mean.
Every window of the trial is then predicted with that z. The gap between the first and last rows is what knowing
the world is worth to this model; the middle row is how much of it 240 frames (6 s, a sixth of a person's trial)
recover.
"""

from __future__ import annotations

import numpy as np

from physlearn.data.shards import TrialSet
from physlearn.inference.config import InferenceConfig
from physlearn.inference.factory import build_inference
from physlearn.models.world_latent import prior_mean, setup_latents

#: Frames of each trial the "z inferred" row's inference sees.
INFERENCE_FRAMES = 240
#: The rows, in the table's order: a short label each.
Z_TRUE, Z_INFERRED, Z_PRIOR = "z true", f"z inferred from {INFERENCE_FRAMES} frames", "z at the prior mean"
ROWS = (Z_TRUE, Z_INFERRED, Z_PRIOR)


def is_conditioned(model) -> bool:
    return bool(getattr(model, "conditioned", False))


def trial_latents(predictor, trials: TrialSet, setups, config: InferenceConfig | None = None) -> dict[str, np.ndarray]:
    """Per row, the z (n_trials, 10) of every trial for ``predictor`` (a loaded conditioned predictor).

    The inference leaves the model's own world where it was (the prior mean for a loaded checkpoint)."""
    config = config or InferenceConfig(method="observer")
    inference = build_inference(config, predictor.model, predictor.weights)
    inferred = []
    for frames in trials.frames:
        inference.reset()
        inference.observe(frames[:INFERENCE_FRAMES])
        inferred.append(inference.z)
    predictor.model.set_world(None)
    n = trials.n_trials
    return {
        Z_TRUE: setup_latents(setups).astype(np.float32),
        Z_INFERRED: np.stack(inferred).astype(np.float32),
        Z_PRIOR: np.tile(prior_mean(), (n, 1)).astype(np.float32),
    }


def row_key(path: str, row: str) -> str:
    """The loss table's key of a conditioned checkpoint's row."""
    return f"{path} | {row}"
