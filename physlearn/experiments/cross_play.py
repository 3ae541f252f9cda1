"""The cross-play stage: every method's final learner scored on fresh held-out trials of every method's play.

The units' test set is half passive, half scripted-interactor trials, so a method whose play looks like those wins
on it (issue 19). Here, once every unit has finished, each unit's final policy plays ``cross_play.trials`` fresh
trials of ``cross_play.frames_per_trial`` frames in its world, with a worker seed the unit never used
(:data:`CROSS_PLAY_SEED_OFFSET`): the passive cursor, the random agent, or the RQN of the unit's last checkpoint at
the epsilon its last frames of experience were played with (:func:`final_epsilon`). The plays of a world's seeds
make that world's column of a method; every unit's final predictor is then scored on one fixed sample of each
column's windows, the trainer's own evaluation (:func:`~physlearn.training.pretrain_predictor.evaluate_loss`, no latent:
what its curve's test loss is). Only methods that play in the unit's world have a column (the ``general`` arm plays
other worlds: a learner row, no column). :mod:`physlearn.evaluation.cross_play` turns the scores into the matrix
and the verdict.

Files, under ``<run>/cross_play/``: ``config.json`` (the ``cross_play`` settings that made them; others are
refused), ``plays/<method>/world<k>_seed<s>.npy`` (a unit's trials, (trials, frames, 22)) and
``scores/<method>/world<k>_seed<s>.json`` (a learner's loss per column, with the plays each column was made of),
each written atomically and skipped when present, so a stopped stage resumes where it was and a finished one
(``done.json``) does nothing again; a score whose columns were made of other plays (methods or seeds added) is
redone.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from physlearn.atomic import write_npy, write_text
from physlearn.config import config_to_dict
from physlearn.data.windows import WindowedSamples
from physlearn.distributed.params import ParameterStore
from physlearn.distributed.workers import RolloutWorker, WorkerSpec
from physlearn.evaluation.cross_play import TEST_SET_COLUMN
from physlearn.evaluation.curves import Curve, world_key
from physlearn.experiments.config import CompareConfig, CrossPlayConfig
from physlearn.experiments.stages import check_made_by, check_stop, mark_stage_done, stage_done
from physlearn.experiments.units import unit_name
from physlearn.methods import METHOD_SPECS, MethodSpec, method_order
from physlearn.runs import CHECKPOINT_DIR, load_checkpoint
from physlearn.training.active_config import ActiveConfig
from physlearn.training.builder import build_predictor_learner
from physlearn.training.pretrain_predictor import evaluate_loss
from physlearn.userfiles import read_json
from physlearn.world.constants import FRAMES_PER_ACTION, OPENING_FRAMES

CROSS_PLAY_DIR = "cross_play"
#: Offset of a play's worker seed from its unit's: the unit's workers draw from the unit's seed, its test set from
#: ``seed + TEST_SEED_OFFSET``, so no cross-play trial repeats a trial the unit played or was tested on.
CROSS_PLAY_SEED_OFFSET = 104_729
_CONFIG_FILE = "config.json"


def play_columns(methods: Sequence[str]) -> list[str]:
    """The methods with a play column: those whose row plays in the unit's own world, in display order."""
    return [m for m in method_order(methods) if m in METHOD_SPECS and METHOD_SPECS[m].worlds == "own"]


def final_epsilon(spec: MethodSpec, unit: ActiveConfig, counters: dict[str, Any]) -> float:
    """The epsilon the unit's last frames of experience were played with: a phase that does not explore (the
    separate framework's play) plays at ``separate.play_epsilon``, one that explores at the schedule's value after
    the checkpoint's finished episodes (from its last restart)."""
    learning = [phase for phase in spec.phases if phase.predictor_learns][-1]
    if not learning.explores:
        return unit.separate.play_epsilon
    episodes = int(counters.get("episodes", 0)) - int(counters.get("epsilon_episodes_offset", 0))
    return unit.rqn.epsilon.value(episodes)


def play_trials(
    unit: ActiveConfig, policy: str, trials: int, frames_per_trial: int, rqn: dict | None = None, epsilon: float = 0.0
) -> np.ndarray:
    """``trials`` fresh trials (trials, frames, 22) of ``policy`` in the unit's world, one batched rollout worker
    with a seed the unit never used; ``rqn`` is the RQN's online weights where the policy is the RQN's.

    A trial is the world's opening (5 frames) and as many whole actions of 5 frames as fit in ``frames_per_trial``,
    one episode: the episode's limit is its number of actions, so no world restarts inside it.
    """
    actions = max(1, (frames_per_trial - OPENING_FRAMES) // FRAMES_PER_ACTION)
    spec = WorkerSpec(
        n_worlds=trials,
        seed=unit.seed + CROSS_PLAY_SEED_OFFSET,
        hidden=unit.rqn.agent.hidden,
        max_episode_actions=actions,
        policy=policy,
        setup=list(unit.setup),
        end_on_catch=False,
    )
    worker = RolloutWorker(0, spec)
    version, handle = -1, None
    if rqn is not None:
        store = ParameterStore(use_ray=False)
        version, handle = store.publish(rqn), store.latest()[1]
    chunk = worker.sample(actions, epsilon, version, handle)
    if not chunk.transition.all():  # cannot happen with the limit above; a restart would splice two episodes
        raise RuntimeError("a cross-play trial restarted inside its episode")
    frames = chunk.frames.transpose(1, 0, 2, 3).reshape(trials, -1, chunk.frames.shape[-1])
    return np.concatenate([chunk.initial_obs, frames], axis=1)


def unit_play(unit: ActiveConfig, settings: CrossPlayConfig) -> np.ndarray:
    """The unit's final policy's cross-play trials (:func:`play_trials`), its RQN and epsilon from its checkpoint."""
    spec = METHOD_SPECS[unit.method]
    rqn, epsilon = None, 0.0
    if spec.policy == "rqn":
        tensors, meta = load_checkpoint(Path(unit.run_dir) / CHECKPOINT_DIR / "latest.pt")
        rqn = tensors["learner"]["network"]
        epsilon = final_epsilon(spec, unit, meta.get("counters", {}))
    return play_trials(unit, spec.policy, settings.trials, settings.frames_per_trial, rqn, epsilon)


def scored_windows(samples: WindowedSamples, count: int, world: int, column: int) -> np.ndarray:
    """One fixed random sample of ``count`` windows (0: all) of a world's play column, the same for every learner."""
    rng = np.random.default_rng(np.random.SeedSequence([CROSS_PLAY_SEED_OFFSET, world, column]))
    return np.sort(samples.epoch_order(rng, count))


def column_losses(unit: ActiveConfig, columns: dict[str, tuple[WindowedSamples, np.ndarray]]) -> dict[str, float]:
    """The unit's final predictor's loss on each column's scored windows."""
    learner = build_predictor_learner(unit)
    tensors, _ = load_checkpoint(Path(unit.run_dir) / CHECKPOINT_DIR / "latest.pt")
    learner.set_state(tensors["predictor"])
    return {
        name: evaluate_loss(learner.model, samples, index, learner.weights)
        for name, (samples, index) in columns.items()
    }


def _identity(config: CompareConfig) -> dict[str, Any]:
    """What every play and score depends on beyond its unit (whose own stage checks it): the stage's settings.
    Methods and seeds may change between runs: a score records which plays made its columns and is redone when they
    differ."""
    return {"cross_play": config_to_dict(config.cross_play)}


class _Stage:
    """The stage's files in ``<run>/cross_play/`` and the work each needs when it is missing."""

    def __init__(self, config: CompareConfig, worlds: Sequence[list[Any]], stop: Any):
        self.root = config.root / CROSS_PLAY_DIR
        self.settings = config.cross_play
        self.index = {world_key(w): k for k, w in enumerate(worlds)}
        self.plays = play_columns(config.methods)
        self.stop = stop
        self.worked = False

    def name(self, unit: ActiveConfig) -> str:
        return unit_name(unit.method, self.index[world_key(unit.setup)], unit.seed)

    def play(self, unit: ActiveConfig) -> Path:
        """The unit's cross-play trials, played when missing."""
        path = self.root / "plays" / f"{self.name(unit)}.npy"
        if not path.exists():
            check_stop(self.stop, "cross-play")
            write_npy(path, unit_play(unit, self.settings).astype(np.float32))
            self.worked = True
        return path

    def columns(self, in_world: Sequence[ActiveConfig]) -> tuple[dict[str, list[str]], dict[str, tuple]]:
        """A world's play columns: which units' plays make each, and its windows with the scored sample."""
        made, columns = {}, {}
        k = self.index[world_key(in_world[0].setup)]
        for c, method in enumerate(self.plays):
            players = [u for u in in_world if u.method == method]
            made[method] = [self.name(u) for u in players]
            samples = WindowedSamples(np.concatenate([np.load(self.play(u)) for u in players]))
            columns[method] = (samples, scored_windows(samples, self.settings.samples, k, c))
        return made, columns

    def scores(self, unit: ActiveConfig, made: dict[str, list[str]], columns: dict[str, tuple]) -> dict[str, float]:
        """The unit's learner's loss per column, scored when missing or made from other plays."""
        path = self.root / "scores" / f"{self.name(unit)}.json"
        if path.exists():
            saved = read_json(path, "cross-play scores")
            if isinstance(saved, dict) and saved.get("columns") == made:
                return dict(saved["losses"])
        check_stop(self.stop, "cross-play")
        losses = column_losses(unit, columns)
        write_text(path, json.dumps({"columns": made, "losses": losses}) + "\n")
        self.worked = True
        return losses


def run_cross_play(
    config: CompareConfig,
    worlds: Sequence[list[Any]],
    units: Sequence[ActiveConfig],
    curves: Sequence[Curve],
    stop: Any = None,
    log: Callable[[str], None] = print,
) -> list[dict[str, Any]] | None:
    """Run (or resume) the stage over the finished ``units`` of the held-out ``worlds``; every learner's loss per
    column as rows (``method``, ``world``, ``seed``, ``column``, ``loss``; the test-set column is each unit's curve's
    last point), or None when the stage is off."""
    if not config.cross_play.enabled:
        return None
    stage = _Stage(config, worlds, stop)
    identity = _identity(config)
    made_by = stage.root / _CONFIG_FILE
    if made_by.exists():
        check_made_by(stage.root, read_json(made_by, "cross-play config"), identity, "the cross-play stage")
    else:
        write_text(made_by, json.dumps(identity, indent=2) + "\n")
    done = stage_done(stage.root, identity)
    began = time.perf_counter()
    final = {(c.method, world_key(c.world), c.seed): c.test_loss[-1] for c in curves}
    rows = []
    for key in stage.index:
        in_world = [u for u in units if world_key(u.setup) == key]
        made, columns = stage.columns(in_world)
        for unit in in_world:
            losses = {**stage.scores(unit, made, columns), TEST_SET_COLUMN: final[(unit.method, key, unit.seed)]}
            where = {"method": unit.method, "world": list(unit.setup), "seed": unit.seed}
            rows.extend({**where, "column": column, "loss": loss} for column, loss in losses.items())
    if done is None or stage.worked:
        seconds = time.perf_counter() - began
        total = seconds + float((done or {}).get("seconds", 0.0))  # a stage redone in part adds to its time
        mark_stage_done(stage.root, {"scores": len(rows), "seconds": total}, identity)
        log(f"cross-play: {len(rows)} scores, {seconds:.0f} s")
    return rows
