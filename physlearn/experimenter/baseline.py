"""The passive-twin baseline of the experimenter's reward (``reward.baseline: passive``).

Why: how fast a world names itself under plain watching varies far more from world to world than what an action
adds to it (scripted experiments gain about 0.1-0.2 nats over watching, docs/experimenter.md), so the raw reward
per episode mostly says which worlds a round drew, and the RQN's learning does not show in it (nor, as a variance,
help its updates). With the baseline every training world has a **twin**: the same setup from the same start, played
passive (``Action.NONE`` every action: the cursor never moves), with its own learner inference and its own reward
signal of the same kind, asked the same question. Each action the paid reward is the agent world's signal minus the
twin's for the same action index: an agent that plays as the twin does is paid exactly 0, and what is paid is what
its play adds over watching that world from that start.

The twin is exact, not a statistical estimate: the simulator is deterministic given a setup and a start, each
learner inference reseeds its own noise at every reset, and the twin's signal is built with the same seed (so
``info_gain`` draws the same pruned spaces), so a passive agent and its twin see the same frames and earn the same.
With the noisy TV on, the twin's simulator is installed from the same config: its kicks are the same seeded
stream, drawn in lockstep with the agent world's (the same physics steps each action), so both worlds get the same
kicks frame by frame and the twin's frames equal a passive agent's there too.

Cost: twice the simulation and twice the learner reads (the twin's world and inference) for every action trained.
The end-of-run evaluation (:func:`.play.evaluate_held_out`) needs no twin: it plays passive on the same worlds.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from physlearn.envs.episodes import EpisodeBatch, none_actions
from physlearn.experimenter.agent import ExperimenterWorlds
from physlearn.experimenter.config import ExperimenterConfig
from physlearn.experimenter.learner import FrozenLearner
from physlearn.experimenter.noisy_tv import NoisyTVConfig, install
from physlearn.experimenter.rewards import RewardConfig, build_reward
from physlearn.world.setups import WorldSetup
from physlearn.world.start_states import StartState

PASSIVE = "passive"


class PassiveTwin:
    """M twin worlds played passive beside the agent's M, each paying its reward signal (module doc).

    ``begin`` starts the twins' episodes on the agent worlds' setups, starts and questions; each ``pay`` (after the
    agent worlds' action) plays one NONE action in every twin and turns the agent worlds' signal for that action
    into what is paid: the signal minus each twin's. ``metrics`` says, per episode so far, the three."""

    def __init__(
        self,
        n_worlds: int,
        learner: FrozenLearner,
        reward: RewardConfig,
        episode_actions: int,
        noisy_tv: NoisyTVConfig,
        seed: int = 0,
    ):
        # The setups and starts are always given, so this rng draws nothing; it is the twin's own all the same.
        self.episode = EpisodeBatch(n_worlds, max_actions=None, rng=np.random.default_rng(seed))
        install(self.episode, noisy_tv)
        self.worlds = ExperimenterWorlds(learner, n_worlds, episode_actions)
        #: The same kind, scale and seed as the agent's signal: on the same frames it pays the same.
        self.signal = build_reward(reward, n_worlds, learner, seed=seed)
        self._none = none_actions(n_worlds)
        #: This episode's sums per world: the agent worlds' signal and what their twins earned.
        self.signal_total = np.zeros(n_worlds)
        self.twin_total = np.zeros(n_worlds)

    def begin(
        self, setups: Sequence[WorldSetup], starts: Sequence[StartState], questions: Sequence[str | None]
    ) -> np.ndarray:
        """New twin episodes: the agent worlds' ``setups``, ``starts`` and ``questions``; the twins' opening frames."""
        obs = self.episode.begin(setups, starts)
        self.signal_total[:], self.twin_total[:] = 0.0, 0.0
        self.worlds.begin(obs, questions)
        for m, (inference, setup, question) in enumerate(zip(self.worlds.inferences, setups, self.worlds.questions)):
            self.signal.begin(m, inference, setup, question)
        return obs

    def rewards(self) -> np.ndarray:
        """One passive action in every twin: what each twin's signal paid for its frames, (M,)."""
        obs = self.episode.step(self._none).obs
        self.worlds.played += 1
        return np.array([self.signal.reward(m, i, obs[m]) for m, i in enumerate(self.worlds.inferences)])

    def pay(self, signal: np.ndarray) -> np.ndarray:
        """What is paid (M,) for one action whose agent-world signal is ``signal`` (M,): the signal minus what each
        twin earned for its passive action of the same index (:meth:`rewards`, played here)."""
        signal = np.asarray(signal, dtype=float)
        twin = self.rewards()
        self.signal_total += signal
        self.twin_total += twin
        return signal - twin

    def metrics(self) -> dict[str, float]:
        """This episode's means over worlds: the agent worlds' raw signal and the twins' (their difference was
        paid, ``experimenter/reward_per_episode``)."""
        return {
            "experimenter/signal_per_episode": float(self.signal_total.mean()),
            "experimenter/twin_reward_per_episode": float(self.twin_total.mean()),
        }

    @property
    def obs(self) -> np.ndarray:
        """The twins' latest frames (M, 5, 22)."""
        return self.episode.obs


def build_baseline(config: ExperimenterConfig, learner: FrozenLearner) -> PassiveTwin | None:
    """The baseline a training config's ``reward.baseline`` names: a :class:`PassiveTwin` of its worlds (its reward,
    noisy TV and seed), or None (``none``: the signal is paid as it is)."""
    if config.reward.baseline != PASSIVE:
        return None
    return PassiveTwin(config.worlds, learner, config.reward, config.episode_actions, config.noisy_tv, seed=config.seed)
