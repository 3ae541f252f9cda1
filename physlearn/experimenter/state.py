"""What the experimenter's RQN sees: the action's 5 frames, each with a context of the question and what the
learner knows so far.

Per frame, after the 22 columns (:class:`~physlearn.agents.rqn.RQNetwork` with ``context``):

* the question's one-hot (7; zeros: no question);
* the learner's z (10; pair coefficients in [-1, 1], log2-masses in [0, 1]: already about unit scale);
* the learner's uncertainty about the question (its entropy over the most it can be: 1 at the prior, 0 known);
* the share of the episode played (0 at its start, 1 at its end).

The RQN's LSTM sees one action's frames, so without the learner's state it could not tell a world it has
just met from one it has already worked out; the context is that memory.
"""

from __future__ import annotations

import numpy as np

from physlearn.experimenter.questions import MASS, QUESTION_CODE_SIZE, question_code
from physlearn.models.world_latent import LATENT_SIZE
from physlearn.observer.hypotheses import N_FORCE_VALUES, N_HEAVY_VALUES

#: Context columns per state frame.
CONTEXT_SIZE = QUESTION_CODE_SIZE + LATENT_SIZE + 2
#: The number of setups the learner weighs (the prior's entropy is its log).
N_SETUPS = 3645


def max_entropy(question: str | None) -> float:
    """The entropy (nats) of the prior on a question: log of its number of answers (None: of the setups)."""
    answers = N_SETUPS if question is None else N_HEAVY_VALUES if question == MASS else N_FORCE_VALUES
    return float(np.log(answers))


def context_row(question: str | None, z: np.ndarray, uncertainty: float, played: float) -> np.ndarray:
    """One world's context (CONTEXT_SIZE,) float32 (module doc)."""
    known = uncertainty / max_entropy(question)
    return np.concatenate([question_code(question), z, [known, played]]).astype(np.float32)


def agent_states(obs: np.ndarray, context: np.ndarray) -> np.ndarray:
    """States (M, 5, 22 + CONTEXT_SIZE) float32: each world's frames (M, 5, 22) with its context (M, C) on every
    frame."""
    tiled = np.broadcast_to(context[:, None, :], (*obs.shape[:2], context.shape[1]))
    return np.concatenate([obs.astype(np.float32), tiled], axis=-1)
