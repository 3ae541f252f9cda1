"""Judgements read from a trial's frames: the learner's (from its z) and the ideal observer's, at set times.

Each trial is asked one question, as people were (Bramley et al. 2018): a **force** question on a named pair
(attract, none or repel) or the **mass** question (which puck is heavy, or none). :func:`trial_question` picks it:
force and mass alternate over the worlds and seeds, the pair drawn from the seed. A question-directed agent is told
it (:meth:`~physlearn.judge.policies.TrialPolicy.reset`); the others ignore it.

A reader (any :class:`~physlearn.inference.base.WorldInference`: the learner, or the ideal observer) is reset and fed
the trial's frames in order, up to each reading point, and scored there on

* ``force``: the share of the six pair questions answered right, ``mass``: whether the heavy puck (or none) is
  right: the answers to everything, as :meth:`~physlearn.inference.base.WorldJudgement.score` gives them;
* ``asked``: the trial's own question answered right; ``other``: the other question's (for a force trial the
  mass question; for a mass trial the share of the six pairs). The reader watches and never acts, so it stands
  where Bramley's **yoked** viewers stood; ``other`` is a yoked viewer asked the question the agent was not;
* ``asked_log_p``: the log probability (nats) the reader gives the true answer of the trial's own question
  (:meth:`~physlearn.inference.base.WorldJudgement.log_scores`): a finer measure of the same judgement, which sees a
  belief that moved toward the truth before the answer flips (the prior's is log 1/3 = -1.10 on a pair question,
  log 1/5 = -1.61 on the mass question). A reader with a point estimate scores 0 when right and the floor when wrong.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from physlearn.inference.base import WorldInference, WorldJudgement
from physlearn.world.constants import FPS
from physlearn.world.setups import PAIR_NAMES, WorldSetup

QUESTION_KINDS = ("force", "mass")
#: The scores of a reading (module doc).
SCORES = ("force", "mass", "asked", "other", "asked_log_p")


def trial_question(world_index: int, seed: int) -> dict[str, str]:
    """The question of world ``world_index``'s trial under ``seed`` (module doc)."""
    kind = QUESTION_KINDS[(world_index + seed) % len(QUESTION_KINDS)]
    if kind == "mass":
        return {"kind": "mass"}
    pair = np.random.default_rng(np.random.SeedSequence([seed, world_index, 7])).integers(len(PAIR_NAMES))
    return {"kind": "force", "pair": PAIR_NAMES[int(pair)]}


def question_name(question: Mapping[str, str]) -> str:
    """A trial's question as the question-directed experimenter names it (``mass``, ``force:AB`` ..): what a
    :class:`~physlearn.judge.policies.TrialPolicy` is told at ``reset``."""
    return question["kind"] if question["kind"] == "mass" else f"{question['kind']}:{question['pair']}"


def score(judgement: WorldJudgement, truth: WorldSetup, question: Mapping[str, str]) -> dict[str, float]:
    """The scores of one reading (module doc)."""
    force, mass = judgement.score(truth)
    pair_log_p, heavy_log_p = judgement.log_scores(truth)
    if question["kind"] == "mass":
        asked, other, asked_log_p = float(mass), force, heavy_log_p
    else:
        pair = PAIR_NAMES.index(question["pair"])
        asked, other = judgement.pair_right(truth, pair), float(mass)
        asked_log_p = float(pair_log_p[pair])
    return {"force": force, "mass": float(mass), "asked": asked, "other": other, "asked_log_p": asked_log_p}


def read_trial(
    reader: WorldInference,
    frames: np.ndarray,
    truth: WorldSetup,
    question: Mapping[str, str],
    read_frames: Sequence[int],
) -> list[dict[str, Any]]:
    """``reader``'s scores at each of ``read_frames`` (frame counts within the trial), fed the frames in order."""
    reader.reset()
    rows, seen = [], 0
    for frame in read_frames:
        reader.observe(frames[seen:frame])
        seen = frame
        rows.append(
            {
                "frame": int(frame),
                "seconds": frame / FPS,
                **score(reader.judgement(), truth, question),
                "uncertainty": float(reader.uncertainty()),
            }
        )
    return rows
