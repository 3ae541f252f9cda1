"""The trained experimenter as a trial policy: ``load_policy(checkpoint)`` (the interface the judge evaluates).

``reset(n_worlds, questions)`` starts a trial (the policy's own learner back at the prior in every world);
``act(frames)`` takes each world's newest frames, as :class:`~physlearn.envs.episodes.EpisodeBatch` records them
(``obs``, (n, 5, 22): the last action's frames, the opening's at the first call) and returns one action per world
(int64), greedy. The policy feeds the frames to its learner before it acts, so pass every action's frames once,
in order; (n, 22) is taken as one new frame per world. A skills-mode experimenter (the checkpoint's
``action_mode``, :mod:`.actions`) chooses a skill at the trial's first action and every ``skill_repeat``-th after and
returns the primitive action it gives on the newest frame, so its actions are 0-5 like any policy's. It sees and
chooses in the puck frame it was trained in (the checkpoint's ``question_frame``, :mod:`.frame`).
"""

from __future__ import annotations

import numpy as np
import torch

from physlearn.agents.rqn import RQNetwork, check_shape, shape_of
from physlearn.config import config_from_dict
from physlearn.errors import InputError
from physlearn.experimenter.actions import Choices, HeldChoice, from_meta
from physlearn.experimenter.agent import ExperimenterWorlds
from physlearn.experimenter.frame import NO_FRAME, check_frame
from physlearn.experimenter.learner import FrozenLearner, LearnerConfig, load_learner
from physlearn.experimenter.state import CONTEXT_SIZE
from physlearn.runs import load_checkpoint
from physlearn.world.constants import FRAMES_PER_ACTION

#: The ``kind`` in an experimenter checkpoint's metadata.
CHECKPOINT_KIND = "experimenter-agent"


class ExperimenterPolicy:
    """The RQN acting greedily on its frames and its own learner's context (module doc)."""

    def __init__(
        self,
        network: RQNetwork,
        learner: FrozenLearner,
        episode_actions: int,
        name: str = "experimenter",
        directed: bool = False,
        choices: Choices | None = None,
        frame: str = NO_FRAME,
    ):
        self.network = network.eval()
        #: What its Q-values choose (primitive actions by default) and for how many actions each is held.
        self.held = HeldChoice(choices if choices is not None else Choices())
        #: Trained on questions (its reward was progress on the one asked): only then does it read the trial's.
        self.directed = directed
        #: The ``question_frame`` it sees its worlds in (:mod:`.frame`).
        self.frame = check_frame(frame)
        self.learner = learner
        self.episode_actions = episode_actions
        self.name = name
        self.worlds: ExperimenterWorlds | None = None
        self._questions: list | None = None
        self._recent: np.ndarray | None = None

    def reset(self, n_worlds: int, questions: list | None = None) -> None:
        self.worlds = ExperimenterWorlds(self.learner, n_worlds, self.episode_actions, self.frame)
        self._questions = questions if self.directed else None
        self._recent = None
        self.held.reset()

    @torch.no_grad()
    def act(self, frames: np.ndarray) -> np.ndarray:
        if self.worlds is None:
            raise RuntimeError("reset() starts a trial before act()")
        frames = np.asarray(frames, dtype=np.float32)
        if frames.ndim == 2:  # one frame per world: keep the last 5 for the RQN's state
            frames = frames[:, None]
        first = self._recent is None
        recent = frames if first else np.concatenate([self._recent, frames], axis=1)
        if recent.shape[1] < FRAMES_PER_ACTION:  # a first single frame: as if the world had rested before it
            recent = np.concatenate([np.repeat(recent[:, :1], FRAMES_PER_ACTION, axis=1), recent], axis=1)
        self._recent = recent[:, -FRAMES_PER_ACTION:]
        if first:
            self.worlds.begin(frames, self._questions)
        else:
            self.worlds.observe(frames)
        return self.held.act(self._greedy, self._recent)

    def _greedy(self) -> np.ndarray:
        """The RQN's greedy choice per world on what it sees now (the newest action's frames and the context)."""
        q = self.network(torch.from_numpy(self.worlds.states(self._recent)))
        return self.worlds.world_choices(q.argmax(dim=1).numpy().astype(np.int64), self.held.choices.skills)


def load_policy(checkpoint_path, name: str | None = None) -> ExperimenterPolicy:
    """The experimenter a ``physlearn experimenter train`` checkpoint holds, with the learner it was trained with."""
    tensors, meta = load_checkpoint(checkpoint_path)
    if meta.get("kind") != CHECKPOINT_KIND or "network" not in tensors:
        raise InputError(str(checkpoint_path), f"is not an experimenter checkpoint (kind {meta.get('kind')!r})")
    weights = tensors["network"]
    choices = from_meta(meta, str(checkpoint_path))
    check_shape(weights, None, str(checkpoint_path), CONTEXT_SIZE, choices.n)
    network = RQNetwork(shape_of(weights)["hidden"], CONTEXT_SIZE, choices.n)
    network.load_state_dict(weights)
    config = meta.get("config", {})
    learner = load_learner(config_from_dict(LearnerConfig, config.get("learner", {})))
    label = name or f"experimenter ({config.get('reward', {}).get('kind', '?')})"
    directed = config.get("questions", "none") != "none"
    frame = check_frame(meta.get("question_frame", NO_FRAME), str(checkpoint_path))
    actions = int(config.get("episode_actions", 60))
    return ExperimenterPolicy(network, learner, actions, label, directed, choices, frame)
