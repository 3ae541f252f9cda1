"""The comparison's first stages: choosing the held-out worlds, and pre-training the predictor and the catch agent.

The predictor learns from general data that never shows a held-out world (those setups are excluded when the data
are generated), so every unit starts from a predictor that has not seen its world. The catch agent learns the catch
and approach reward only. Each stage writes its marker (:mod:`physlearn.experiments.stages`) only when it ran to its
budget; a stopped stage raises :class:`~physlearn.experiments.stages.JobStopped` and resumes on the next run.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from physlearn.data.generate import DataConfig, generate, set_identity
from physlearn.data.shards import MANIFEST
from physlearn.errors import InputError
from physlearn.experiments.config import CompareConfig
from physlearn.experiments.stages import JobStopped, check_made_by, check_stop, mark_stage_done, stage_done
from physlearn.progress import ProgressBar
from physlearn.runs import Run, prepare_run
from physlearn.runs.checkpoints import matching_meta
from physlearn.training.catch import CatchConfig, CatchTrainer
from physlearn.training.pretrain_predictor import PretrainConfig, pretrain
from physlearn.userfiles import read_json
from physlearn.world.setups import WorldSetup, all_setups

#: The dissertation's two experiment worlds (6.4.1) lead the held-out list.
DISSERTATION_WORLDS = ([0, 3, 0, 3, -3, 0, "B"], [0, 0, 0, 0, 0, 0, "same"])
#: The general data sets: (trials from the config, interactive fraction, no-force fraction, seed offset).
_PRETRAIN_SETS = {"train": ("train_trials", 0.3, 0.3, 1), "test": ("test_trials", 0.5, 0.0, 2)}
#: Test windows scored after every pre-training epoch.
PRETRAIN_TEST_SAMPLES = 10_000
#: The keys of ``pretrain`` each stage's output depends on (its marker records them, see stage_done).
_PREDICTOR_KEYS = (
    "train_trials",
    "test_trials",
    "frames_per_trial",
    "epochs",
    "epoch_samples",
    "batch_size",
    "lr",
    "kind",
    "hidden",
    "free_motion",
)
#: Keys recorded only for a conditioned predictor, so the markers of stages made before they existed still match.
_CONDITIONED_KEYS = ("conditioned", "prior_share")
_CATCH_KEYS = ("catch_actions", "catch_minutes", "catch_worlds")


def predictor_stage_config(config: CompareConfig, excluded: list[list[Any]]) -> dict[str, Any]:
    """What the pre-trained predictor depends on: its ``pretrain`` keys, the seed and the held-out worlds."""
    p = config.pretrain
    keys = _PREDICTOR_KEYS + (_CONDITIONED_KEYS if p.conditioned else ())
    return {
        "pretrain": {k: getattr(p, k) for k in keys},
        "world_seed": config.world_seed,
        "held_out_worlds": excluded,
    }


def catch_stage_config(config: CompareConfig) -> dict[str, Any]:
    """What the pre-trained catch agent depends on."""
    p = config.pretrain
    return {
        "pretrain": {k: getattr(p, k) for k in _CATCH_KEYS},
        "world_seed": config.world_seed,
        # The marker's key from before ``active`` had an ``rqn`` section, kept so finished stages are still found.
        "active": {"agent": {"hidden": config.active.rqn.agent.hidden}},
    }


def held_out_worlds(n: int, seed: int) -> list[list[Any]]:
    """``n`` distinct world setups: the dissertation's experiment worlds, then random setups that have forces."""
    chosen = [WorldSetup.parse(w) for w in DISSERTATION_WORLDS[:n]]
    candidates = [s for s in all_setups() if s.has_forces and s not in chosen]
    rng = np.random.default_rng(seed)
    for k in rng.permutation(len(candidates))[: max(0, n - len(chosen))]:
        chosen.append(candidates[k])
    return [s.to_list() for s in chosen]


def pretrain_predictor(config: CompareConfig, excluded: list[list[Any]], progress: bool, stop: Any = None) -> str:
    """A small predictor pre-trained on general data that never shows the held-out worlds; returns its checkpoint."""
    p = config.pretrain
    if p.predictor_checkpoint:
        return p.predictor_checkpoint
    if p.conditioned and p.kind != "relational":
        raise InputError("pretrain.conditioned", f"needs pretrain.kind relational, got {p.kind!r}")
    root = config.root / "pretrain"
    run_dir = root / "predictor"
    identity = predictor_stage_config(config, excluded)
    done = stage_done(run_dir, identity)
    if done is not None:
        return done["checkpoint"]
    for name, (trials_key, interactive, no_force, seed_offset) in _PRETRAIN_SETS.items():
        out = root / f"data_{name}"
        trials = getattr(p, trials_key)
        data = DataConfig(
            name=name,
            trials=trials,
            frames_per_trial=p.frames_per_trial,
            interactive_fraction=interactive,
            no_force_fraction=no_force,
            seed=config.world_seed + seed_offset,
            exclude_setups=excluded,
            trials_per_shard=max(1, trials // 4),
            workers=0 if config.serial else 2,
        )
        if not (out / MANIFEST).exists():
            generate(data, out, progress=progress)
        else:  # a set of an earlier run: only if it is the set this config asks for
            made = read_json(out / MANIFEST, "trial set manifest")
            check_made_by(out, made.get("config") if isinstance(made, dict) else None, set_identity(data), "this set")
        check_stop(stop, "pre-training data")
    pre = PretrainConfig(
        run_dir=str(run_dir),
        train_data=str(root / "data_train"),
        test_data=str(root / "data_test"),
        lr=p.lr,
        epochs=p.epochs,
        batch_size=p.batch_size,
        epoch_samples=p.epoch_samples,
        test_samples=PRETRAIN_TEST_SAMPLES,
        checkpoint_every=p.epochs,
        seed=config.world_seed,
    )
    pre.model.kind = p.kind
    pre.model.hidden = p.hidden
    pre.model.relational.free_motion = p.free_motion
    pre.model.relational.conditioned = p.conditioned
    pre.prior_share = p.prior_share
    resume = Run(run_dir, tensorboard=False).latest_checkpoint() is not None
    # pretrain() handles SIGINT/SIGTERM itself (it writes a last checkpoint and returns "stopped"), so a signal here
    # may reach only its flag: both are checked.
    result = pretrain(pre, resume=resume, progress=progress)
    if result["stopped"] or stop or result["epochs"] < p.epochs:
        raise JobStopped("predictor pre-training")
    mark_stage_done(
        run_dir,
        {
            "checkpoint": result["checkpoint"],
            "epochs": result["epochs"],
            "steps": result["steps"],
            "test_loss": result["test_loss"],
        },
        identity,
    )
    return result["checkpoint"]


def pretrain_agent(config: CompareConfig, progress: bool, stop: Any = None) -> str:
    """A catch agent trained for ``catch_actions`` actions (catch + approach reward only); returns its checkpoint.

    The budget is a count, so one seed gives the same agent on any machine; ``catch_minutes`` is only a cap over all
    runs of the stage, and the stage's ``done.json`` says whether it cut the stage (:func:`catch_stage_note`).
    """
    p = config.pretrain
    if p.agent_checkpoint:
        return p.agent_checkpoint
    run_dir = config.root / "pretrain" / "catch"
    latest = run_dir / "checkpoints" / "latest.pt"
    identity = catch_stage_config(config)
    done = stage_done(run_dir, identity)
    if done is not None and latest.exists():
        return str(latest)
    minutes_left = p.catch_minutes - _seconds_trained(latest) / 60 if p.catch_minutes > 0 else 0.0
    actions_done = _counters(latest).get("actions", 0)
    reason = "time" if p.catch_minutes > 0 and minutes_left <= 0 else "budget"
    if actions_done < p.catch_actions and reason == "budget":
        catch = CatchConfig(
            seed=config.world_seed,
            run_dir=str(run_dir),
            total_actions=p.catch_actions,
            max_minutes=minutes_left,
            checkpoint_every_s=30.0,
            log_every_s=10.0,
            serial=config.serial,
        )
        catch.agent.hidden = config.active.rqn.agent.hidden
        catch.rollout.worlds_per_worker = p.catch_worlds
        run, checkpoint = prepare_run(catch, resume=latest.exists())
        bar = ProgressBar(p.catch_actions, "catch pre-training", "action", enabled=progress)
        trainer = CatchTrainer(catch, run, resume_from=checkpoint)

        def show(t: CatchTrainer) -> None:
            bar.show(t.counters["actions"], eps=f"{t.epsilon():.2f}", caught=t.counters["caught"])

        result = trainer.train(stop=stop, progress=show)
        bar.close()
        run.close()
        if result["reason"] == "stopped" or stop:
            raise JobStopped("catch pre-training")
        reason = result["reason"]
    counters = _counters(latest)
    mark_stage_done(
        run_dir,
        {
            "checkpoint": str(latest),
            "actions": counters.get("actions", 0),
            "budget_actions": p.catch_actions,
            "seconds": counters.get("seconds", 0.0),
            "cap_minutes": p.catch_minutes,
            "cut_by_cap": reason == "time",
        },
        identity,
    )
    return str(latest)


def catch_stage_note(config: CompareConfig) -> str | None:
    """One sentence on how catch pre-training ended (its actions, and whether the time cap cut it); None if not run."""
    done = stage_done(config.root / "pretrain" / "catch")
    if done is None or "actions" not in done:
        return None
    text = f"Catch pre-training: {done['actions']:,} actions of its budget of {done['budget_actions']:,}"
    if done.get("cut_by_cap"):
        cap = done["cap_minutes"]
        return text + f", cut by its time cap of {cap} minutes (so another machine gives another agent)."
    return text + " (ended on its count, not on time)."


def _counters(checkpoint: Path) -> dict[str, Any]:
    """The counters the checkpoint holds: those of the metadata its ``.pt`` was saved with (empty without one)."""
    meta_path = checkpoint.with_suffix(".json")
    if not meta_path.exists():
        return {}
    meta = matching_meta(checkpoint, read_json(meta_path, "checkpoint metadata"))
    return meta.get("counters", {}) if meta is not None else {}


def _seconds_trained(checkpoint: Path) -> float:
    """Seconds of catch training a checkpoint holds (0 without one), so a resumed stage's cap counts what is left."""
    return float(_counters(checkpoint).get("seconds", 0.0))
