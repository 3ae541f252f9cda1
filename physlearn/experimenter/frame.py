"""The question's puck frame (``question_frame``): what the experimenter's RQN sees and chooses, relabelled so that
the asked pair is always pucks A and B.

Why. A question-directed experimenter is told its question as a one-hot and paid for progress on it. With the pucks
as the world names them it must learn six separate mappings from ``force:XY`` to "experiment on X and Y", each
from the twelfth of the episodes that ask it, and measured it grabbed the same pucks whatever it was asked. The
physics and the learner treat the four pucks alike, so relabelling them changes nothing but the names: under
``canonical`` a force question on the pair (X, Y) is seen as ``force:AB`` in a world whose pucks are reordered X,
Y, then the other two in their order, and one learnt "experiment on the asked pair" serves all six pairs.

A world's frame is its **order**: ``order[k]`` is the world's puck that the RQN sees as puck k. The mass question,
no question and ``question_frame: none`` have the identity order, so those RQNs see and act as before. Under a
non-identity order the RQN sees the per-puck columns of its frames (held flags and puck states;
:mod:`physlearn.world.layout`) and the learner's z (pair coefficients and log2-masses;
:mod:`physlearn.models.world_latent`) relabelled, and the question as the canonical pair's; a skill it chooses
aims, in the world, at ``order[target]`` (:func:`physlearn.agents.skills.retargeted`). Primitive actions (cursor
pushes and clicks) name no puck, so they act as chosen. The learner, its uncertainty and the reward stay in the
world's own labels: only the RQN's view is relabelled.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import cache

import numpy as np

from physlearn.errors import InputError
from physlearn.experimenter.questions import FORCE_QUESTIONS
from physlearn.models.world_latent import FORCES, LATENT_SIZE, MASSES
from physlearn.world.constants import N_PUCKS
from physlearn.world.layout import HELD, PUCK_STATE_SIZE, PUCKS, puck_view
from physlearn.world.setups import PAIRS

#: ``question_frame``: the world's own labels, or the asked pair as A and B.
NO_FRAME = "none"
CANONICAL = "canonical"
QUESTION_FRAMES = (NO_FRAME, CANONICAL)
#: The order that relabels nothing.
IDENTITY = tuple(range(N_PUCKS))
#: The question a force question is seen as under ``canonical``: the first pair's (A, B).
CANONICAL_QUESTION = FORCE_QUESTIONS[0]


def check_frame(frame: str, where: str = "question_frame") -> str:
    """``frame`` if it is one of :data:`QUESTION_FRAMES`, else a one-line :class:`~physlearn.errors.InputError`."""
    if frame not in QUESTION_FRAMES:
        raise InputError(where, f"{frame!r} is not a question frame ({', '.join(QUESTION_FRAMES)})")
    return frame


def puck_order(question: str | None, frame: str) -> tuple[int, ...]:
    """The order (module doc) of a world asked ``question`` under ``frame``: for a force question on (X, Y) under
    ``canonical``, X, Y, then the other two pucks in their order; else the identity."""
    if check_frame(frame) == NO_FRAME or question not in FORCE_QUESTIONS:
        return IDENTITY
    pair = PAIRS[FORCE_QUESTIONS.index(question)]
    return pair + tuple(k for k in IDENTITY if k not in pair)


def seen_question(question: str | None, frame: str) -> str | None:
    """The question as the RQN is told it: every force question is :data:`CANONICAL_QUESTION` under ``canonical``."""
    return CANONICAL_QUESTION if check_frame(frame) == CANONICAL and question in FORCE_QUESTIONS else question


def inverse(order: Sequence[int]) -> tuple[int, ...]:
    """The order that undoes ``order``: relabelling by one then the other gives back the world's labels."""
    return tuple(int(k) for k in np.argsort(order))


def relabel_frames(frames: np.ndarray, order: Sequence[int]) -> np.ndarray:
    """A copy of one world's frames (..., 22) with puck k's held flag and state those of the world's puck
    ``order[k]``; the cursor's columns name no puck and stay."""
    order = list(order)
    frames = np.asarray(frames)
    out = frames.copy()
    out[..., HELD] = frames[..., HELD][..., order]
    out[..., PUCKS] = puck_view(frames)[..., order, :].reshape(*frames.shape[:-1], PUCK_STATE_SIZE)
    return out


def _pair_sources(order: Sequence[int]) -> list[int]:
    """Per pair (i, j) of :data:`PAIRS`, the index of the world's pair (order[i], order[j]) (pairs are unordered)."""
    return [PAIRS.index(tuple(sorted((order[i], order[j])))) for i, j in PAIRS]


def relabel_latent(z: np.ndarray, order: Sequence[int]) -> np.ndarray:
    """A copy of z (LATENT_SIZE,) with pair (i, j)'s coefficient that of the world's pair (order[i], order[j]) and
    puck k's log2-mass that of the world's puck ``order[k]``."""
    z = np.asarray(z)
    if z.shape[-1] != LATENT_SIZE:
        raise ValueError(f"z has {z.shape[-1]} entries, not {LATENT_SIZE}")
    out = z.copy()
    out[..., FORCES] = z[..., FORCES][..., _pair_sources(order)]
    out[..., MASSES] = z[..., MASSES][..., list(order)]
    return out


@cache
def _skill_map(order: tuple[int, ...]) -> np.ndarray:
    """:func:`physlearn.agents.skills.retargeted` of ``order``, built once per order (at most 24): it is asked for
    every world at every decision."""
    from physlearn.agents.skills import retargeted

    table = retargeted(order)
    table.flags.writeable = False  # shared between calls
    return table


def world_skills(skills: np.ndarray, orders: Sequence[Sequence[int]]) -> np.ndarray:
    """The skills (n,) the RQN chose in each world's frame, as they act in the world: puck k's skill aims at the
    world's puck ``orders[m][k]``."""
    skills = np.asarray(skills, dtype=np.int64)
    return np.array([_skill_map(tuple(order))[s] for s, order in zip(skills, orders)], dtype=np.int64)
