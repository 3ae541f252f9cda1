"""Trials of M worlds played by a policy, scored by the learner: the evaluation the trainer ends with.

A policy has the interface the judge evaluates (``name``, ``reset(n_worlds, questions)``, ``act(frames)``;
:mod:`physlearn.experimenter.policy`). Every policy plays the same held-out setups from the same starts, and one
learner (its own inference per world) watches every policy's frames, so identification is scored alike.
"""

from __future__ import annotations

from collections.abc import Collection, Sequence
from functools import lru_cache

import numpy as np

from physlearn.envs.episodes import EpisodeBatch
from physlearn.errors import InputError
from physlearn.experimenter.actions import Choices, HeldChoice
from physlearn.experimenter.agent import ExperimenterWorlds
from physlearn.experimenter.learner import FrozenLearner
from physlearn.experimenter.noisy_tv import NoisyTVConfig, install, noisy_tv_share
from physlearn.experimenter.questions import MASS, QUESTIONS
from physlearn.experimenter.rewards import learner_uncertainty
from physlearn.observer.hypotheses import full_space
from physlearn.world.cursor import N_ACTIONS, Action
from physlearn.world.layout import HELD
from physlearn.world.setups import WorldSetup, random_setup
from physlearn.world.start_states import StartState, sample_start

#: The seed of the fixed shuffle of the 3,645 setups that picks the held-out ones (:func:`is_held_out`).
HELD_OUT_SHUFFLE_SEED = 20261221
#: How the held-out setups are picked, as stage identities record it: a change here makes older training stages
#: (which drew from other setups) refused, not reused.
HELD_OUT_RULE = f"every k-th of the setups shuffled with seed {HELD_OUT_SHUFFLE_SEED}"


@lru_cache(maxsize=1)
def _held_out_ranks() -> np.ndarray:
    """Each setup's place (in ``full_space()`` order) in a fixed shuffle of the 3,645."""
    ranks = np.empty(len(full_space()), dtype=np.int64)
    ranks[np.random.default_rng(HELD_OUT_SHUFFLE_SEED).permutation(len(ranks))] = np.arange(len(ranks))
    return ranks


def is_held_out(setup: WorldSetup, every: int) -> bool:
    """Whether a setup is held out of training: every ``every``-th of the 3,645 in a fixed shuffle.

    Not every ``every``-th in ``full_space()`` order: the heavy puck is that order's fastest index over its five
    choices, so at ``every`` 5 the held-out setups all had puck A heavy and training never did."""
    return _held_out_ranks()[full_space().index(setup)] % every == 0


def check_held_out(meta: dict, config, source: str) -> None:
    """Refuse (one-line :class:`InputError` naming ``source``) to evaluate a checkpoint on held-out worlds that its
    training may have drawn: one trained under another :data:`HELD_OUT_RULE` or another ``held_out_every`` than
    ``config``'s. A checkpoint that records no rule (saved before it was recorded) is taken as trained under this
    one."""
    rule = meta.get("held_out_rule", HELD_OUT_RULE)
    if rule != HELD_OUT_RULE:
        raise InputError(source, f"was trained holding out {rule!r}, not {HELD_OUT_RULE!r}: its held-out worlds differ")
    every = meta.get("config", {}).get("held_out_every", config.held_out_every)
    if every != config.held_out_every:
        raise InputError(
            source,
            f"was trained holding out every {every}-th setup, not every {config.held_out_every}-th: its "
            "held-out worlds would include ones it trained on",
        )


def draw_setups(
    rng: np.random.Generator, n: int, every: int, held_out: bool, exclude: Collection[WorldSetup] = ()
) -> list[WorldSetup]:
    """``n`` random setups, all held out (``held_out``) or none, and none of ``exclude`` (another evaluation's
    held-out worlds: the judge's, whose order is not the 3,645's)."""
    setups = []
    while len(setups) < n:
        setup = random_setup(rng, True)
        if is_held_out(setup, every) == held_out and setup not in exclude:
            setups.append(setup)
    return setups


class RandomPolicy:
    """Uniform random actions."""

    name = "random"

    def __init__(self, seed: int = 0):
        self.rng = np.random.default_rng(seed)
        self.n_worlds = 0

    def reset(self, n_worlds: int, questions: list | None = None) -> None:
        self.n_worlds = n_worlds

    def act(self, frames: np.ndarray) -> np.ndarray:
        return self.rng.integers(0, N_ACTIONS, size=len(frames)).astype(np.int64)


class RandomSkillPolicy:
    """Uniform random skills, each held for ``choices.repeat`` actions: what a skills-mode experimenter does before
    it learns (its exploration), to tell what the skills give from what the RQN learnt."""

    name = "random skills"

    def __init__(self, choices: Choices, seed: int = 0):
        self.rng = np.random.default_rng(seed)
        self.held = HeldChoice(choices)
        self.n_worlds = 0

    def reset(self, n_worlds: int, questions: list | None = None) -> None:
        self.n_worlds = n_worlds
        self.held.reset()

    def act(self, frames: np.ndarray) -> np.ndarray:
        return self.held.act(self._draw, np.asarray(frames))

    def _draw(self) -> np.ndarray:
        return self.rng.integers(0, self.held.choices.n, size=self.n_worlds)


class PassivePolicy:
    """The cursor never moves."""

    name = "passive"

    def reset(self, n_worlds: int, questions: list | None = None) -> None:
        self.n_worlds = n_worlds

    def act(self, frames: np.ndarray) -> np.ndarray:
        return np.full(len(frames), int(Action.NONE), dtype=np.int64)


def play_trials(
    policy,
    learner: FrozenLearner,
    setups: Sequence[WorldSetup],
    starts: Sequence[StartState],
    actions: int,
    questions: Sequence[str | None] | None = None,
    noisy_tv: NoisyTVConfig | None = None,
    checkpoints: Sequence[int] = (),
) -> dict:
    """``policy`` plays one trial of ``actions`` in each world; the learner's identification at its end.

    Returns per-world arrays ``force_accuracy``, ``mass_correct``, ``uncertainty`` (about each world's question,
    nats), ``id_progress`` (its drop over the trial, from the opening's: an id_progress experimenter's reward per
    episode at scale 1), ``holding_share`` (frames holding a puck), with the noisy TV on ``noisy_tv_share``, and
    ``curve``: per checkpoint (actions played) the mean ``force_accuracy`` and ``mass_accuracy`` then.
    """
    n = len(setups)
    episode = EpisodeBatch(n, max_actions=None)
    if noisy_tv is not None:
        install(episode, noisy_tv)
    watcher = ExperimenterWorlds(learner, n, actions)
    obs = episode.begin(list(setups), list(starts))
    watcher.begin(obs, questions)
    opening = np.array([learner_uncertainty(i, q) for i, q in zip(watcher.inferences, watcher.questions)])
    policy.reset(n, None if questions is None else list(questions))
    trial = [obs.copy()]
    curve = {}
    for played in range(1, actions + 1):
        obs = episode.step(policy.act(obs.copy())).obs
        watcher.observe(obs)
        trial.append(obs.copy())
        if played in checkpoints:
            force, mass = watcher.identification(setups)
            curve[played] = {"force_accuracy": float(force.mean()), "mass_accuracy": float(mass.mean())}
    force, mass = watcher.identification(setups)
    uncertainty = np.array([learner_uncertainty(i, q) for i, q in zip(watcher.inferences, watcher.questions)])
    result = {
        "force_accuracy": force,
        "mass_correct": mass,
        "uncertainty": uncertainty,
        "id_progress": opening - uncertainty,
        "curve": curve,
    }
    frames = np.concatenate(trial, axis=1)  # (n, 5 (actions + 1), 22)
    result["holding_share"] = (frames[..., HELD].max(axis=-1) > 0.5).mean(axis=1)
    if noisy_tv is not None and noisy_tv.on:
        result["noisy_tv_share"] = np.array([noisy_tv_share(f, noisy_tv.puck) for f in frames])
    return result


def held_out_worlds(seed: int, n: int, every: int) -> tuple[list[WorldSetup], list[StartState]]:
    """The evaluation's ``n`` held-out setups and their starts, from ``seed``."""
    rng = np.random.default_rng(seed)
    setups = draw_setups(rng, n, every, held_out=True)
    return setups, [sample_start(rng) for _ in range(n)]


def draw_questions(mode: str, n: int, rng: np.random.Generator) -> list[str | None]:
    """``n`` worlds' questions for ``ExperimenterConfig.questions``: none, random (drawn from ``rng``), or one.

    ``random`` draws as the judge asks (:func:`physlearn.judge.judging.trial_question`) and as people were asked:
    the mass question half the time, else the force question on a uniformly drawn pair. Uniform over the seven
    questions would ask about mass one episode in seven, so a question-directed agent would hardly train on the
    question half its judged trials ask."""
    if mode == "none":
        return [None] * n
    if mode == "random":
        pairs = [q for q in QUESTIONS if q != MASS]
        mass = rng.random(n) < 0.5
        drawn = rng.integers(0, len(pairs), n)
        return [MASS if m else pairs[k] for m, k in zip(mass, drawn)]
    return [mode] * n


def evaluate_held_out(config, policy, learner: FrozenLearner) -> dict:
    """``policy``, random and passive play on the same ``config.eval_worlds`` held-out worlds for
    ``config.eval_actions`` (questions drawn as in training, from their own seed), and in skills mode random skills
    too (:class:`RandomSkillPolicy`); per agent the means over the worlds, the ``curve`` at
    ``config.eval_checkpoints`` and ``per_world``."""
    c = config
    if c.eval_worlds == 0:
        return {}
    setups, starts = held_out_worlds(c.seed + 1_000_003, c.eval_worlds, c.held_out_every)
    questions = draw_questions(c.questions, c.eval_worlds, np.random.default_rng(c.seed + 2_000_003))
    out = {}
    players = [("experimenter", policy), ("random", RandomPolicy(c.seed)), ("passive", PassivePolicy())]
    choices = Choices(c.action_mode, c.skill_repeat)
    if choices.skills:
        players.insert(2, ("random_skills", RandomSkillPolicy(choices, c.seed)))
    for key, player in players:
        result = play_trials(player, learner, setups, starts, c.eval_actions, questions, c.noisy_tv, c.eval_checkpoints)
        curve = result.pop("curve")
        out[key] = {name: float(np.mean(values)) for name, values in result.items()}
        out[key]["curve"] = curve
        out[key]["per_world"] = {name: values.tolist() for name, values in result.items()}
    out["worlds"] = [s.to_list() for s in setups]
    out["questions"] = questions
    return out
