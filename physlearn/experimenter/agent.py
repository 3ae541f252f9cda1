"""The experimenter in M worlds at once: one learner inference per world, its question, and the RQN's states.

One class for training (:mod:`physlearn.experimenter.train`, which feeds the frames through a reward signal)
and for the trained policy (:mod:`physlearn.experimenter.policy`, which feeds them to the learner directly), so
both build the RQN's input the same way, and both see it in the question's puck frame (:mod:`.frame`) alike.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from physlearn.experimenter.frame import (
    IDENTITY,
    NO_FRAME,
    check_frame,
    puck_order,
    relabel_frames,
    relabel_latent,
    seen_question,
    world_skills,
)
from physlearn.experimenter.learner import FrozenLearner
from physlearn.experimenter.questions import check_question
from physlearn.experimenter.rewards import learner_uncertainty
from physlearn.experimenter.state import CONTEXT_SIZE, agent_states, context_row


class ExperimenterWorlds:
    """Per world: the learner's inference (from the prior at each episode's start), the question asked and the puck
    order the RQN sees it in (``frame``: a ``question_frame``, :mod:`.frame`)."""

    def __init__(self, learner: FrozenLearner, n_worlds: int, episode_actions: int, frame: str = NO_FRAME):
        self.learner = learner
        self.frame = check_frame(frame)
        self.n_worlds = n_worlds
        self.episode_actions = episode_actions
        self.inferences = [learner.inference() for _ in range(n_worlds)]
        self.questions: list[str | None] = [None] * n_worlds
        #: Per world, which of its pucks the RQN sees as puck k (:func:`.frame.puck_order` of its question).
        self.orders: list[tuple[int, ...]] = [IDENTITY] * n_worlds
        #: Actions played in each world's episode so far.
        self.played = np.zeros(n_worlds, dtype=np.int64)

    def begin(self, opening: np.ndarray, questions: Sequence[str | None] | None = None) -> None:
        """New episodes in every world: the learner back at the prior, then its opening frames (M, 5, 22)."""
        questions = [None] * self.n_worlds if questions is None else list(questions)
        if len(questions) != self.n_worlds:
            raise ValueError(f"{len(questions)} questions for {self.n_worlds} worlds")
        self.questions = [check_question(q) for q in questions]
        self.orders = [puck_order(q, self.frame) for q in self.questions]
        self.played[:] = 0
        for inference, frames in zip(self.inferences, opening):
            inference.reset()
            inference.observe(np.asarray(frames, dtype=np.float32))

    def observe(self, frames: np.ndarray) -> None:
        """One action's frames (M, 5, 22) into every world's learner."""
        for inference, world_frames in zip(self.inferences, frames):
            inference.observe(np.asarray(world_frames, dtype=np.float32))
        self.played += 1

    def context(self) -> np.ndarray:
        """(M, CONTEXT_SIZE) float32: each world's question and what its learner knows (:mod:`.state`), in the
        world's frame (its uncertainty is about the question whatever its labels)."""
        rows = [
            context_row(
                seen_question(q, self.frame),
                relabel_latent(inference.z, order),
                learner_uncertainty(inference, q),
                min(1.0, played / self.episode_actions),
            )
            for inference, q, order, played in zip(self.inferences, self.questions, self.orders, self.played)
        ]
        return np.stack(rows) if rows else np.zeros((0, CONTEXT_SIZE), dtype=np.float32)

    def states(self, obs: np.ndarray) -> np.ndarray:
        """The RQN's states (M, 5, 22 + CONTEXT_SIZE) for the worlds' latest frames ``obs`` (M, 5, 22), each
        world's pucks in its order."""
        seen = np.stack([relabel_frames(o, order) for o, order in zip(obs, self.orders)]) if len(obs) else obs
        return agent_states(seen, self.context())

    def world_choices(self, choices: np.ndarray, skills: bool) -> np.ndarray:
        """The RQN's choices (M,) as they act in the worlds: a skill (``skills``) chosen among the relabelled pucks
        aims at the puck it stands for; primitive actions name no puck."""
        if not skills or self.frame == NO_FRAME:
            return np.asarray(choices, dtype=np.int64)
        return world_skills(choices, self.orders)

    def identification(self, setups) -> tuple[np.ndarray, np.ndarray]:
        """Per world: the share of the six pair questions its learner answers right, and whether the heavy puck."""
        scores = [inference.judgement().score(setup) for inference, setup in zip(self.inferences, setups)]
        return np.array([s[0] for s in scores]), np.array([s[1] for s in scores], dtype=float)
