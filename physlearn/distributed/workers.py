"""Rollout workers: M batched worlds stepped by the episode engine, a CPU copy of the agent, chunks of many actions.

A worker steps its worlds through :class:`~physlearn.envs.episodes.EpisodeBatch` with next-step
autoreset, the same engine the gymnasium envs and catch evaluation use. For catch training an
episode ends on a catch or after ``max_episode_actions`` actions; for active learning
(``end_on_catch=False``, a fixed ``setup``) only at the action limit (a trial). The world then
restarts with a new start state (and a new random setup unless one is fixed); its next step is
its opening NONE action, whose frames are its first observation, not a transition. Policies
(:mod:`physlearn.agents.policies`): ``rqn`` (epsilon-greedy over the published weights), ``random``, and
``passive`` (NONE every action, so nothing is ever held). Every action is one batched forward pass over all M
worlds. What a worker is (its worlds, policy, seed, episode rules) is one typed :class:`WorkerSpec`.
``sample(n_actions, epsilon, version, handle)`` first pulls weights if ``version`` is newer than
the ones it holds, then runs ``n_actions`` actions of all worlds and returns a :class:`Chunk`.

The same class is used serially (a plain object) and on Ray (``ray.remote(RolloutWorker)``);
given the same seed, weights and epsilons, both give the same chunks.
"""

from __future__ import annotations

import dataclasses
import time
import warnings
from dataclasses import dataclass

import numpy as np
import ray
import torch

from physlearn.agents.policies import POLICIES, make_policy
from physlearn.distributed.params import VariableClient
from physlearn.envs.episodes import EpisodeBatch, EpisodeEnd, WorldChooser, none_actions
from physlearn.observer.config import ObserverConfig
from physlearn.observer.play import InfoGain, hypothesis_sample
from physlearn.world.constants import FRAMES_PER_ACTION
from physlearn.world.layout import FRAME_SIZE
from physlearn.world.setups import WorldSetup

#: Offset between workers' perception-noise seeds for the information-gain observer.
NOISE_SEED_STRIDE = 7919


@dataclass
class Chunk:
    """T actions of a worker's M worlds, time-major: what a worker returns and the learner consumes."""

    #: (T, M, 5, 22) float32: every world's frames of action t.
    frames: np.ndarray
    #: (T, M) int64 action ids.
    actions: np.ndarray
    #: (T, M) float32 rewards (extrinsic from the worker; learners may add intrinsic ones).
    rewards: np.ndarray
    #: (T, M) bool: the action ended its episode with a catch (no bootstrap).
    terminal: np.ndarray
    #: (T, M) bool: false where a world restarted by the previous action ran its opening instead.
    transition: np.ndarray
    #: Episodes that ended in the chunk.
    episodes: list[EpisodeEnd]
    #: The weights version the worker acted with (-1: none yet).
    version: int
    #: Whether the worker pulled new weights for this chunk.
    pulled: bool
    worker: int
    #: Which life of the worker (a restarted Ray actor starts a new stream of observations).
    incarnation: int
    #: (M, 5, 22) float32 first observations, on the first chunk of a worker's life; else None.
    initial_obs: np.ndarray | None = None
    #: Wall seconds the worker spent on the chunk.
    seconds: float = 0.0
    #: (T, M) float32 information gain (nats) of each action's frames, where the worker computes it; else None.
    info_gain: np.ndarray | None = None

    @property
    def stream(self) -> tuple[int, int]:
        """(worker, incarnation): one continuous stream of observations per world."""
        return self.worker, self.incarnation

    @property
    def n_steps(self) -> int:
        """Actions of every world in the chunk (T)."""
        return len(self.actions)

    @property
    def n_transitions(self) -> int:
        """Actions that were transitions of an episode (openings excluded)."""
        return int(self.transition.sum())

    @property
    def env_frames(self) -> int:
        """Frames simulated for the chunk, openings included."""
        return self.actions.size * FRAMES_PER_ACTION


def worker_seed(seed: int, worker: int, incarnation: int = 0) -> np.random.SeedSequence:
    """Per-worker seeds derived from one seed (RLlib-style); a restarted worker gets a fresh stream."""
    return np.random.SeedSequence([seed, worker, incarnation])


def worker_seeds(seed: int, worker: int, incarnation: int = 0) -> tuple[np.random.SeedSequence, np.random.SeedSequence]:
    """(agent seed, world seed) of a worker: the world seed draws its worlds' setups and starts."""
    agent_seed, world_seed = worker_seed(seed, worker, incarnation).spawn(2)
    return agent_seed, world_seed


@dataclass(frozen=True)
class WorkerSpec:
    """Everything a rollout worker is made of, the same for every worker of a pool (each adds its index).

    It travels to a Ray actor as plain data; a trainer's builder makes it from the trainer's config."""

    #: Batched worlds the worker steps side by side (M).
    n_worlds: int = 64
    #: The pool's seed; each worker derives its own streams from it and its index (:func:`worker_seeds`).
    seed: int = 0
    #: The RQN's hidden size (the ``rqn`` policy's copy of the agent).
    hidden: int = 22
    #: An episode ends after this many actions (a trial), if no catch ended it first.
    max_episode_actions: int = 500
    #: Who plays: a name of :data:`~physlearn.agents.policies.POLICIES`.
    policy: str = "rqn"
    #: A fixed world setup ``[AB, AC, AD, BC, BD, CD, heavy]``; None: a random setup per episode.
    setup: list | None = None
    #: A catch ends the episode (catch training); else only the action limit does (active learning).
    end_on_catch: bool = True
    #: Each world's first episode is cut short at a random point, spreading the worlds over a trial's phases.
    stagger_episodes: bool = False
    #: The information-gain observer's settings (``hypotheses`` and :class:`ObserverConfig` fields); None: none.
    info_gain: dict | None = None

    def __post_init__(self) -> None:
        if self.policy not in POLICIES:
            raise ValueError(f"policy must be one of {tuple(POLICIES)}, got {self.policy!r}")

    def reseeded(self, seed: int) -> WorkerSpec:
        """The same workers from another seed (a resumed run's workers move on from the chunks already played)."""
        return dataclasses.replace(self, seed=seed)


class RolloutWorker:
    """M worlds and an actor; ``sample`` returns one :class:`Chunk` (see the module doc)."""

    def __init__(self, worker: int = 0, spec: WorkerSpec | None = None):
        torch.set_num_threads(1)
        spec = spec if spec is not None else WorkerSpec()
        self.spec = spec
        self.worker = worker
        self.incarnation = _incarnation()
        agent_seed, world_seed = worker_seeds(spec.seed, worker, self.incarnation)
        n_worlds = spec.n_worlds
        self.n_worlds = n_worlds
        self.policy = spec.policy
        client = VariableClient() if spec.policy == "rqn" else None
        self.agent = make_policy(spec.policy, spec.hidden, int(agent_seed.generate_state(1)[0]), client)
        setup = list(spec.setup) if spec.setup else None
        chooser = WorldChooser(WorldSetup.parse(setup) if setup else None)
        rng = np.random.default_rng(world_seed)
        self.engine = EpisodeBatch(
            n_worlds, spec.end_on_catch, spec.max_episode_actions, autoreset=True, chooser=chooser, rng=rng
        )
        self.obs = self.engine.begin().astype(np.float32)
        self._initial: np.ndarray | None = self.obs.copy()
        if spec.stagger_episodes:
            # Each world's first episode is cut short at a random point, so the worlds are spread
            # over the phases of a trial (fast starts, slow ends) instead of all restarting at
            # once; a learner fed by them then sees a steady mix rather than waves.
            self.engine.stagger(rng)
        self._passive = none_actions(n_worlds)
        #: The ideal observer's per-world posteriors (``info_gain``: ObserverConfig fields and ``hypotheses``).
        info_gain = spec.info_gain
        self.info_gain = make_info_gain(n_worlds, setup, info_gain, worker) if info_gain is not None else None
        if self.info_gain is not None:
            self.info_gain.begin(self.obs)

    def sample(self, n_actions: int, epsilon: float, version: int | None = None, handle=None) -> Chunk:
        """Pull weights if ``version`` moved, then run ``n_actions`` actions of every world."""
        began = time.perf_counter()
        pulled = bool(self.agent.update(version, handle))
        m = self.n_worlds
        frames = np.empty((n_actions, m, FRAMES_PER_ACTION, FRAME_SIZE), dtype=np.float32)
        actions = np.empty((n_actions, m), dtype=np.int64)
        rewards = np.empty((n_actions, m), dtype=np.float32)
        terminal = np.empty((n_actions, m), dtype=bool)
        transition = np.empty((n_actions, m), dtype=bool)
        ended: list[EpisodeEnd] = []
        gains = np.zeros((n_actions, m), dtype=np.float32) if self.info_gain is not None else None
        for t in range(n_actions):
            act = self.agent.select_action(self.obs, epsilon)
            step = self.engine.step(act)
            frames[t] = step.obs
            actions[t] = np.where(step.transition, act, self._passive)
            rewards[t] = step.extrinsic
            terminal[t] = step.terminated
            transition[t] = step.transition
            ended.extend(step.ended)
            self.obs = frames[t]
            if gains is not None:
                gains[t] = self.info_gain.rewards(frames[t], step.transition)
        self.obs = self.obs.copy()
        initial, self._initial = self._initial, None
        return Chunk(
            frames,
            actions,
            rewards,
            terminal,
            transition,
            ended,
            self.agent.version,
            pulled,
            self.worker,
            self.incarnation,
            initial,
            time.perf_counter() - began,
            gains,
        )


def make_info_gain(n_worlds: int, setup: list | None, settings: dict, worker: int = 0) -> InfoGain:
    """The worker's information-gain observer: ``settings`` holds ``hypotheses`` (how many setups, the true one
    included; 0: all) and any :class:`ObserverConfig` field. Computed here, beside the frames, because the replay
    is CPU-heavy and every worker has a core of its own, where the learner is one process."""
    if not setup:
        raise ValueError("the information-gain reward needs a fixed world setup")
    settings = dict(settings)
    n = int(settings.pop("hypotheses", 0))
    config = ObserverConfig(**settings)
    config.validate()
    space = hypothesis_sample(WorldSetup.parse(setup), n, config.seed)  # the same sample in every worker
    # Each worker its own perception-noise draws.
    return InfoGain(n_worlds, dataclasses.replace(config, seed=config.seed + NOISE_SEED_STRIDE * worker), space)


def _incarnation() -> int:
    """How many times this Ray actor has been restarted (0 outside Ray)."""
    if not ray.is_initialized():
        return 0
    ctx = ray.get_runtime_context()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            reconstructed = ctx.get_actor_id() is not None and ctx.was_current_actor_reconstructed
    except Exception:  # pragma: no cover - outside an actor the context may not answer
        return 0
    return 1 + int(time.time_ns() % 1_000_000) if reconstructed else 0
