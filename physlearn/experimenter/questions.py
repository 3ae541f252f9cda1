"""The questions people were asked (Bramley et al. 2018), as the question-directed experimenter's input.

A question is the mass question (which puck is heavy, or none) or the force question on one named pair (attract,
none, repel). The learner's uncertainty about a question is the entropy (nats) of its posterior's marginal on
that question's answers, so progress on one question is blind to what the frames say about the others.
"""

from __future__ import annotations

import numpy as np

from physlearn.errors import InputError
from physlearn.observer.posterior import entropy_of, marginals_of
from physlearn.world.setups import PAIR_NAMES

#: The mass question's name; the force questions are ``force:AB`` .. ``force:CD`` in the setup's pair order.
MASS = "mass"
#: The force questions, one per pair in :data:`~physlearn.world.setups.PAIRS` order.
FORCE_QUESTIONS = tuple(f"force:{pair}" for pair in PAIR_NAMES)
QUESTIONS = (MASS, *FORCE_QUESTIONS)
#: Width of a question's one-hot code (all zeros: no question, the undirected experimenter).
QUESTION_CODE_SIZE = len(QUESTIONS)


def check_question(question: str | None, where: str = "question") -> str | None:
    """``question`` if it is one of :data:`QUESTIONS` (or None), else :class:`~physlearn.errors.InputError`."""
    if question is not None and question not in QUESTIONS:
        raise InputError(where, f"{question!r} is not a question ({', '.join(QUESTIONS)})")
    return question


def question_code(question: str | None) -> np.ndarray:
    """The one-hot (7,) float32 of a question; zeros for none."""
    code = np.zeros(QUESTION_CODE_SIZE, dtype=np.float32)
    if question is not None:
        code[QUESTIONS.index(check_question(question))] = 1.0
    return code


def question_entropy(log_post: np.ndarray, space, question: str | None) -> float:
    """The entropy (nats) of a log posterior over ``space`` on one question; ``None``: the whole posterior's."""
    if question is None:
        return entropy_of(log_post)
    forces, heavy = marginals_of(log_post, space)
    marginal = heavy if question == MASS else forces[FORCE_QUESTIONS.index(question)]
    with np.errstate(divide="ignore"):
        return entropy_of(np.log(marginal))
