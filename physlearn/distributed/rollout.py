"""Rollout workers: M batched worlds, a CPU copy of the agent, chunks of many actions per call.

A worker runs :class:`~physlearn.world.simulator.BatchedWorlds` directly with its own episode
bookkeeping. For catch training an episode ends on a catch or after ``max_episode_actions``
actions; for active learning (``end_on_catch=False``, a fixed ``setup``) it ends only at the
action limit (a trial). Then the world restarts at once with a new start state (and a new random
setup unless one is fixed); its first observation is the 5 opening frames of one NONE action.
Policies: ``rqn`` (epsilon-greedy over the published weights), ``random``, and ``passive`` (the
cursor never moves: NONE every action, so nothing is ever held). Every action is one batched forward
pass over all M worlds. ``sample(n_actions, epsilon, version, handle)`` first pulls weights if
``version`` is newer than the ones it holds, then runs ``n_actions`` actions of all worlds and
returns a chunk (numpy arrays, time-major):

- ``next_obs`` (T, M, 5, 22) float32: every world's frames of action t;
- ``actions`` / ``rewards`` / ``terminal`` / ``transition`` (T, M): ``transition`` false where a world
  restarted by the previous action ran its opening NONE action instead (those frames are its
  first observation, not a transition); ``terminal`` marks a catch (no bootstrap);
- ``initial_obs`` (M, 5, 22) on the first chunk of a worker's life (also after a restart), else None;
- ``episodes``: (actions, caught) of each episode finished in the chunk;
- ``version``: the weights version it acted with; ``worker``, ``incarnation``, ``seconds``.

The same class is used serially (a plain object) and on Ray (``ray.remote(RolloutWorker)``);
given the same seed, weights and epsilons, both give the same chunks.
"""

from __future__ import annotations

import time

import numpy as np

from physlearn.agents.random_agent import RandomAgent
from physlearn.agents.rqn import RQNActor
from physlearn.distributed.params import VariableClient
from physlearn.envs.rewards import extrinsic_reward
from physlearn.world.cursor import Action
from physlearn.world.setups import WorldSetup, random_setup
from physlearn.world.simulator import BatchedWorlds
from physlearn.world.start_states import sample_starts

POLICIES = ("rqn", "random", "passive")


def worker_seed(seed: int, worker: int, incarnation: int = 0) -> np.random.SeedSequence:
    """Per-worker seeds derived from one seed (RLlib-style); a restarted worker gets a fresh stream."""
    return np.random.SeedSequence([seed, worker, incarnation])


class RolloutWorker:
    """M catch worlds and an actor; ``sample`` returns one chunk (see the module doc)."""

    def __init__(
        self,
        worker: int = 0,
        n_worlds: int = 64,
        seed: int = 0,
        hidden: int = 22,
        max_episode_actions: int = 500,
        policy: str = "rqn",
        setup: list | None = None,
        end_on_catch: bool = True,
        stagger_episodes: bool = False,
    ):
        import torch

        torch.set_num_threads(1)
        self.worker = worker
        self.incarnation = _incarnation()
        seq = worker_seed(seed, worker, self.incarnation)
        agent_seed, world_seed = seq.spawn(2)
        self.rng = np.random.default_rng(world_seed)
        self.n_worlds = n_worlds
        self.max_episode_actions = max_episode_actions
        self.end_on_catch = end_on_catch
        self.setup = WorldSetup.parse(setup) if setup else None
        if policy not in POLICIES:
            raise ValueError(f"policy must be one of {POLICIES}, got {policy!r}")
        self.policy = policy
        if policy in ("random", "passive"):
            self.agent = RandomAgent(int(agent_seed.generate_state(1)[0]))
        else:
            self.agent = RQNActor(hidden, seed=int(agent_seed.generate_state(1)[0]), client=VariableClient())
        self.worlds = BatchedWorlds(n_worlds)
        self._reset(np.arange(n_worlds))
        self.obs = self.worlds.run_opening().astype(np.float32)
        self._initial = self.obs.copy()
        self.opening = np.zeros(n_worlds, dtype=bool)
        # Staggered: each world's first episode is cut short at a random point, so the worlds are
        # spread over the phases of a trial (fast starts, slow ends) instead of all restarting at
        # once; a learner fed by them then sees a steady mix rather than waves.
        self.episode_actions = self.rng.integers(0, max_episode_actions, n_worlds) if stagger_episodes else np.zeros(n_worlds, dtype=np.int64)
        self._initial_pending = True
        self.total_actions = 0

    def _reset(self, idx: np.ndarray) -> None:
        setups = [self.setup or random_setup(self.rng) for _ in idx]
        self.worlds.reset_worlds(idx, setups, sample_starts(self.rng, len(idx)))

    def _act(self, epsilon: float) -> np.ndarray:
        if self.policy == "passive":
            return np.full(self.n_worlds, Action.NONE, dtype=np.int64)
        return self.agent.select_action(self.obs, epsilon)

    def get_info(self) -> dict:
        return {"worker": self.worker, "incarnation": self.incarnation, "version": self.agent.version, "total_actions": self.total_actions}

    def sample(self, n_actions: int, epsilon: float, version: int | None = None, handle=None) -> dict:
        """Pull weights if ``version`` moved, then run ``n_actions`` actions of every world."""
        began = time.perf_counter()
        pulled = self.agent.update(version, handle)
        m = self.n_worlds
        next_obs = np.empty((n_actions, m, 5, 22), dtype=np.float32)
        actions = np.empty((n_actions, m), dtype=np.int64)
        rewards = np.empty((n_actions, m), dtype=np.float32)
        terminal = np.empty((n_actions, m), dtype=bool)
        transition = np.empty((n_actions, m), dtype=bool)
        episodes: list[tuple[int, bool]] = []
        frames = np.empty((m, 5, 22))
        for t in range(n_actions):
            act = self._act(epsilon)
            act[self.opening] = Action.NONE  # the opening of a restarted world
            self.worlds.step_action(act, out=frames)
            reward, caught = extrinsic_reward(self.obs[:, -1].astype(np.float64), frames[:, -1])
            playing = ~self.opening
            caught &= playing
            self.episode_actions += playing
            ended_by_catch = caught & self.end_on_catch
            done = playing & (ended_by_catch | (self.episode_actions >= self.max_episode_actions))
            next_obs[t] = frames
            actions[t] = act
            rewards[t] = np.where(playing, reward, 0.0)
            terminal[t] = ended_by_catch
            transition[t] = playing
            self.obs = next_obs[t]
            for w in np.flatnonzero(done):
                episodes.append((int(self.episode_actions[w]), bool(caught[w])))
            self.opening = done
            if done.any():
                idx = np.flatnonzero(done)
                self._reset(idx)
                self.episode_actions[idx] = 0
        self.obs = self.obs.copy()
        self.total_actions += n_actions * m
        chunk = {
            "next_obs": next_obs,
            "actions": actions,
            "rewards": rewards,
            "terminal": terminal,
            "transition": transition,
            "initial_obs": None,
            "episodes": episodes,
            "version": self.agent.version,
            "pulled": pulled,
            "worker": self.worker,
            "incarnation": self.incarnation,
            "seconds": time.perf_counter() - began,
        }
        if self._initial_pending:
            chunk["initial_obs"] = self._initial
            self._initial_pending = False
        return chunk


def _incarnation() -> int:
    """How many times this Ray actor has been restarted (0 outside Ray)."""
    try:
        import warnings

        import ray

        if ray.is_initialized():
            ctx = ray.get_runtime_context()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                reconstructed = ctx.get_actor_id() is not None and ctx.was_current_actor_reconstructed
            if reconstructed:
                return 1 + int(time.time_ns() % 1_000_000)
    except Exception:  # pragma: no cover - best effort
        pass
    return 0
