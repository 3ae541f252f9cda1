"""World inference by gradient steps on z against the recent frames' loss, the network frozen.

After each ``observe`` the model's weighted one-step loss over a batch of the recent windows is minimised over z by
Adam (``GradientConfig``: steps scale with the frames observed, between ``min_steps`` and ``max_steps``). z starts
at the prior mean and is kept within a box around the values setups take (:data:`Z_LOW`, :data:`Z_HIGH`), where
pre-training showed the network z, after moving the masses so that the lightest puck is 1 kg (:func:`project`).
Which windows the loss is over and how they are predicted is ``GradientConfig.windows``
(:mod:`physlearn.inference.likelihood`: by default the free-motion windows, by the world's free step with z's pair
forces). The model's own world (:meth:`~physlearn.models.relational.RelationalPredictor.set_world`) follows the
estimate, so its predictions use z.

``adapt_network`` (``adapt: world+network``): the network's weights are trained on the same batches too (Adam at
``network_lr``), the dissertation's continued training beside z; ``reset`` restores the pre-trained weights.

``uncertainty()`` is the fit's loss on the recent windows (lower: the frames are better explained); it is not a
posterior's entropy.
"""

from __future__ import annotations

import copy

import numpy as np
import torch

from physlearn.inference.base import WorldJudgement
from physlearn.inference.config import GradientConfig
from physlearn.inference.history import FrameHistory
from physlearn.inference.likelihood import predict, scored_targets
from physlearn.models.lstm import weighted_loss
from physlearn.models.relational import RelationalPredictor
from physlearn.models.world_latent import FORCES, LATENT_SIZE, MASSES, prior_mean

#: The box z is kept in: pair coefficients within [-1.5, 1.5] (setups give -1, 0, 1), log2-masses within
#: [0, 1.5] (setups give 0 and 1).
Z_LOW = np.zeros(LATENT_SIZE, dtype=np.float32)
Z_HIGH = np.zeros(LATENT_SIZE, dtype=np.float32)
Z_LOW[FORCES], Z_HIGH[FORCES] = -1.5, 1.5
Z_LOW[MASSES], Z_HIGH[MASSES] = 0.0, 1.5


class GradientInference:
    """z by gradient descent on the recent frames' loss (:class:`~physlearn.inference.base.WorldInference`)."""

    def __init__(
        self,
        model: RelationalPredictor,
        weights: torch.Tensor,
        config: GradientConfig | None = None,
        adapt_network: bool = False,
    ):
        self.model = model
        self.weights = weights.float()
        self.config = config or GradientConfig()
        self.adapt_network = adapt_network
        self._pretrained = copy.deepcopy(model.state_dict()) if adapt_network else None
        self.reset()

    def reset(self) -> None:
        self.history = FrameHistory()
        self.frames_seen = 0
        self.rng = np.random.default_rng(self.config.seed)
        if self._pretrained is not None:
            self.model.load_state_dict(self._pretrained)
        self._z = torch.nn.Parameter(torch.from_numpy(prior_mean()))
        params = [{"params": [self._z], "lr": self.config.lr}]
        if self.adapt_network:
            params.append({"params": list(self.model.parameters()), "lr": self.config.network_lr})
        self.optimizer = torch.optim.Adam(params)
        self._loss_value = float("nan")
        self.model.set_world(None)

    @property
    def z(self) -> np.ndarray:
        return self._z.detach().numpy().copy()

    def uncertainty(self) -> float:
        return self._loss_value

    def judgement(self) -> WorldJudgement:
        return WorldJudgement.from_latent(self.z)

    def _steps(self, new_frames: int) -> int:
        c = self.config
        return int(np.clip(round(c.steps_per_frame * new_frames), c.min_steps, c.max_steps))

    def observe(self, frames: np.ndarray) -> None:
        self.history.append(frames)
        self.frames_seen = len(self.history)
        recent = self.history.recent_targets(self.config.recent_frames)
        recent = scored_targets(self.history, recent, self.config.windows)
        if len(recent) == 0:
            return
        self._fit(recent, self._steps(len(frames)))

    def _loss(self, targets: np.ndarray) -> torch.Tensor:
        x, y = self.history.windows(targets)
        free = torch.from_numpy(self.history.free[targets])
        damped = torch.from_numpy(self.history.damped(targets))
        pred = predict(self.model, torch.from_numpy(x), self._z, free, self.config.windows, damped)
        return weighted_loss(pred, torch.from_numpy(y), self.weights)

    def _fit(self, recent: np.ndarray, steps: int) -> None:
        frozen = [p for p in self.model.parameters() if p.requires_grad] if not self.adapt_network else []
        for p in frozen:
            p.requires_grad_(False)
        try:
            for _ in range(steps):
                batch = self.config.batch
                chosen = recent if len(recent) <= batch else self.rng.choice(recent, batch, replace=False)
                loss = self._loss(chosen)
                self.optimizer.zero_grad(set_to_none=True)
                loss.backward()
                self.optimizer.step()
                with torch.no_grad():
                    self._z.copy_(project(self._z))
            with torch.no_grad():
                self._loss_value = float(self._loss(recent))
        finally:
            for p in frozen:
                p.requires_grad_(True)
        self.model.set_world(self._z)


def project(z: torch.Tensor) -> torch.Tensor:
    """z moved to where setups lie: the lightest puck at log2-mass 0 (a setup has at most one heavy puck, so its
    lightest is 1 kg; forces alone fix only mass ratios, ``k_ij`` scaling with ``s_ij M_j``), then into the box
    :data:`Z_LOW`..:data:`Z_HIGH`."""
    z = z.clone()
    z[MASSES] = z[MASSES] - z[MASSES].min()
    return torch.maximum(torch.minimum(z, torch.from_numpy(Z_HIGH)), torch.from_numpy(Z_LOW))
