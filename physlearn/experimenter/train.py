"""Training the experimenter across worlds: each episode a new random setup, the learner frozen, z inferred online.

Every round, M worlds begin episodes on new training setups (the held-out ones never, :func:`.play.is_held_out`, nor
``exclude_setups``: a judge run's held-out worlds), each world's learner back at the prior; a question is drawn per
world where ``questions`` asks for one. Each action the RQN picks (epsilon-greedy on its state: the frames and the
learner's context, :mod:`.state`), the world steps, the reward signal feeds the frames to that world's learner and
pays what they were worth (:mod:`.rewards`), and the transition goes to the RQN's replay (with ``action_mode:
skills`` the RQN picks a skill instead, held for ``skill_repeat`` actions, :mod:`.actions`: one transition a
decision, its reward the sum of its actions', its discount per decision); the RQN trainer
(:class:`~physlearn.agents.trainer.RQNTrainer`) pays the updates it earned. An episode's end is a time limit (the
last transition bootstraps). The run logs per round the reward per episode and the learner's identification at the
episodes' end, saves the RQN in the agent checkpoint format (networks and optimiser; its metadata says the kind, the
context width, the config, the held-out rule and the reading version), and ends with the trained policy, random and
passive play on held-out worlds (``summary.json``).
"""

from __future__ import annotations

import json
import time

import numpy as np
import torch

from physlearn.agents.trainer import RQNTrainer
from physlearn.config import config_to_dict
from physlearn.envs.episodes import EpisodeBatch
from physlearn.experimenter.actions import Choices
from physlearn.experimenter.agent import ExperimenterWorlds
from physlearn.experimenter.baseline import build_baseline
from physlearn.experimenter.config import ExperimenterConfig
from physlearn.experimenter.learner import load_learner
from physlearn.experimenter.noisy_tv import install
from physlearn.experimenter.play import HELD_OUT_RULE, draw_questions, draw_setups, evaluate_held_out
from physlearn.experimenter.policy import CHECKPOINT_KIND, ExperimenterPolicy
from physlearn.experimenter.rewards import build_reward, learner_uncertainty
from physlearn.experimenter.state import CONTEXT_SIZE
from physlearn.inference.factory import READING_VERSION
from physlearn.world.layout import HELD
from physlearn.world.setups import WorldSetup
from physlearn.world.start_states import sample_start

SUMMARY_FILE = "summary.json"


class ExperimenterTrainer:
    """The loop of the module doc over one :class:`ExperimenterConfig`; ``run`` (a :class:`~physlearn.runs.Run`) is
    where metrics and checkpoints go (None: nowhere)."""

    def __init__(self, config: ExperimenterConfig, run=None):
        torch.set_num_threads(config.threads)
        self.config = config
        self.run = run
        self.rng = np.random.default_rng(config.seed)
        self.learner = load_learner(config.learner)
        #: What the RQN chooses (primitive actions, or skills held for ``skill_repeat`` actions).
        self.choices = Choices(config.action_mode, config.skill_repeat)
        self.agent = RQNTrainer(
            config,
            config.seed,
            publish=lambda weights: 0,
            device=config.device,
            context=CONTEXT_SIZE,
            actions=self.choices.n,
        )
        self.episode = EpisodeBatch(config.worlds, max_actions=None, rng=self.rng)
        install(self.episode, config.noisy_tv)
        self.worlds = ExperimenterWorlds(self.learner, config.worlds, config.episode_actions, config.question_frame)
        self.signal = build_reward(config.reward, config.worlds, self.learner, seed=config.seed)
        #: ``reward.baseline: passive``: the passive twins whose signal is subtracted from it (None: paid as it is).
        self.twin = build_baseline(config, self.learner)
        #: Setups never trained on beside every ``held_out_every``-th: ``exclude_setups`` (the judge's held-out worlds).
        self.excluded = frozenset(WorldSetup.parse(w) for w in config.exclude_setups)
        self.episodes = 0
        self.actions = 0
        #: The RQN's decisions (its transitions): one an action in primitive mode, one a skill in skills mode.
        self.decisions = 0
        self.rounds = 0

    @torch.no_grad()
    def act(self, states: np.ndarray, epsilon: float) -> np.ndarray:
        q = self.agent.learner.network(torch.as_tensor(states, device=self.agent.learner.device))
        actions = q.argmax(dim=1).cpu().numpy().astype(np.int64)
        explore = self.rng.random(len(actions)) < epsilon
        actions[explore] = self.rng.integers(0, self.choices.n, int(explore.sum()))
        return actions

    def play_round(self) -> dict[str, float]:
        """One episode in every world; the round's metrics."""
        c = self.config
        setups = draw_setups(self.rng, c.worlds, c.held_out_every, held_out=False, exclude=self.excluded)
        starts = [sample_start(self.rng) for _ in setups]
        obs = self.episode.begin(setups, starts)
        questions = draw_questions(c.questions, c.worlds, self.rng)
        self.worlds.begin(obs, questions)
        for m, (inference, setup, question) in enumerate(zip(self.worlds.inferences, setups, questions)):
            self.signal.begin(m, inference, setup, question)
        if self.twin is not None:
            self.twin.begin(setups, starts, questions)
        states = self.worlds.states(obs)
        self.agent.replay.start_streams(0, states)
        epsilon = c.epsilon.value(self.episodes)
        total = np.zeros(c.worlds)
        no_end = np.zeros(c.worlds, dtype=bool)
        held_frames = np.zeros(c.worlds)
        learnt: dict[str, list[float]] = {}
        for decision in range(self.choices.decisions(c.episode_actions)):
            choices = self.act(states, epsilon)
            rewards = np.zeros(c.worlds)
            acting = self.worlds.world_choices(choices, self.choices.skills)  # the replay keeps the RQN's own
            for _ in range(min(self.choices.repeat, c.episode_actions - decision * self.choices.repeat)):
                obs = self.episode.step(self.choices.actions(acting, obs)).obs
                signal = np.array([self.signal.reward(m, i, obs[m]) for m, i in enumerate(self.worlds.inferences)])
                rewards += signal if self.twin is None else self.twin.pay(signal)
                held_frames += (obs[..., HELD].max(axis=-1) > 0.5).sum(axis=1)
                self.worlds.played += 1
                self.actions += c.worlds
            total += rewards
            states = self.worlds.states(obs)
            self.agent.replay.add(0, choices, rewards.astype(np.float32), states, no_end)
            for key, value in self.agent.learn(c.worlds).items():
                learnt.setdefault(key, []).append(value)
            self.decisions += c.worlds
        self.episodes += c.worlds
        self.rounds += 1
        force, mass = self.worlds.identification(setups)
        uncertainty = [learner_uncertainty(i, q) for i, q in zip(self.worlds.inferences, questions)]
        return {
            "experimenter/reward_per_episode": float(total.mean()),
            **({} if self.twin is None else self.twin.metrics()),
            "experimenter/force_accuracy_at_end": float(force.mean()),
            "experimenter/mass_accuracy_at_end": float(mass.mean()),
            "experimenter/uncertainty_at_end": float(np.mean(uncertainty)),
            "experimenter/holding_share": float(held_frames.mean() / (obs.shape[1] * c.episode_actions)),
            "experimenter/epsilon": epsilon,
            **{key: float(np.mean(values)) for key, values in learnt.items()},
        }

    def policy(self) -> ExperimenterPolicy:
        """The trained RQN as a trial policy (a copy: training on does not change it)."""
        import copy

        network = copy.deepcopy(self.agent.learner.network).cpu()
        return ExperimenterPolicy(
            network,
            self.learner,
            self.config.episode_actions,
            f"experimenter ({self.config.reward.kind})",
            choices=self.choices,
            frame=self.config.question_frame,
        )

    def evaluate(self) -> dict:
        """The trained policy, random and passive play on the same held-out worlds (:func:`.play.evaluate_held_out`)."""
        return evaluate_held_out(self.config, self.policy(), self.learner)

    def save(self, name: str = "latest"):
        if self.run is None:
            return None
        meta = {
            "step": self.episodes,
            "kind": CHECKPOINT_KIND,
            "config": config_to_dict(self.config),
            "hidden": self.config.agent.hidden,
            "context": CONTEXT_SIZE,
            **self.choices.meta(),
            "question_frame": self.config.question_frame,
            # What it trained on that no config key says: the setups held out of it, and the learner's reading code.
            "held_out_rule": HELD_OUT_RULE,
            "reading_version": READING_VERSION,
            "counters": {
                "episodes": self.episodes,
                "actions": self.actions,
                "decisions": self.decisions,
                "updates": self.agent.updates,
            },
        }
        return self.run.save_checkpoint(name, self.agent.get_state(), meta)

    def train(self, stop=None, progress=None) -> dict:
        """Rounds to the budget (or the time cap, or ``stop``), then a checkpoint and the evaluation."""
        c = self.config
        began = time.perf_counter()
        reason = "budget"
        while self.episodes < c.episodes:
            if stop is not None and stop:
                reason = "stopped"
                break
            if c.max_minutes and time.perf_counter() - began > 60 * c.max_minutes:
                reason = "time"
                break
            metrics = self.play_round()
            if self.run is not None:
                self.run.log(self.episodes, metrics)
            if progress is not None:
                progress(self, metrics)
        checkpoint = self.save()
        result = {
            "reason": reason,
            "episodes": self.episodes,
            "actions": self.actions,
            "decisions": self.decisions,
            "updates": self.agent.updates,
            "seconds": round(time.perf_counter() - began, 1),
            "checkpoint": None if checkpoint is None else str(checkpoint),
        }
        if reason != "stopped":
            result["evaluation"] = self.evaluate()
            if self.run is not None:
                (self.run.root / SUMMARY_FILE).write_text(json.dumps(result, indent=1))
        return result
