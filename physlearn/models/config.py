"""The world predictor's architecture config, apart from the models so each model module can name it.

It holds the relational model's own config as a field, so it sits above :mod:`physlearn.models.relational`;
the models import it only for their annotations.
"""

from __future__ import annotations

from dataclasses import dataclass

from physlearn.config import option
from physlearn.models.relational import RelationalConfig

KINDS = ("additive", "direct", "relational")


@dataclass
class ModelConfig:
    """The predictor's architecture."""

    kind: str = option(
        "additive",
        "additive: LSTM predicting the change from the last input frame; direct: LSTM predicting the frame; "
        "relational: interaction network over the pucks predicting each one's change",
        choices=KINDS,
    )
    hidden: int = option(22, "LSTM hidden size (the dissertation's 22; additive and direct)", min=1, max=4096)
    zero_init_output: bool = option(
        False, "start the output layer at zero (an Additive model then starts as the infinite-inertia baseline)"
    )
    relational: RelationalConfig = option(RelationalConfig(), "the relational model's size (kind relational)")
