"""The comparison: does a predictor fed by the curious agent learn a new world faster?

For N held-out world setups (never used in pre-training) and S random seeds, every method of
:mod:`physlearn.methods` continues the same pre-trained predictor in the world on the same budget of frames. The
stages, in order (``docs/architecture.md`` draws them):

1. held-out worlds and pre-training (:mod:`physlearn.experiments.pretraining`): general data, predictor, catch agent;
2. units (:mod:`physlearn.experiments.units`): one per (method, world, seed), ``parallel_units`` at a time, their
   results filed in the driver's run directory;
3. the cross-play test (:mod:`physlearn.experiments.cross_play`): every learner on fresh trials of every method's
   final play (``cross_play``; on by default);
4. the video of a curious agent (:mod:`physlearn.experiments.video`);
5. the report (:mod:`physlearn.evaluation.report`): ``curves.jsonl``, ``report.md`` with the table, verdict and
   figures, written last.

Every stage is skipped when its output is complete, so an interrupted comparison resumes where it stopped and a
finished unit never runs again. A signal in any stage ends the whole job (:class:`JobStopped`): no later stage runs.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

from physlearn.atomic import write_text
from physlearn.config import config_to_dict, save_config
from physlearn.evaluation.cross_play import cross_play_section, cross_play_summary
from physlearn.evaluation.curves import Curve, world_key, write_curves
from physlearn.evaluation.identification_report import identification_section
from physlearn.evaluation.report import (
    add_unit_records,
    agent_training_section,
    behaviour_section,
    relative_section,
    write_report,
)
from physlearn.experiments.config import CompareConfig, validate
from physlearn.experiments.cross_play import play_columns, run_cross_play
from physlearn.experiments.pretraining import catch_stage_note, held_out_worlds, pretrain_agent, pretrain_predictor
from physlearn.experiments.stages import check_stop
from physlearn.experiments.units import run_units, unit_configs, unit_summaries
from physlearn.experiments.video import record_video
from physlearn.methods import AGENT_METHODS, CURIOUS_METHODS
from physlearn.progress import ProgressBar
from physlearn.ray_session import init_ray

_NOTES = (
    "Frames of experience count the fresh frames each predictor trained on (one pass each); the separate "
    "framework's agent-training frames are not counted (they teach the agent, not the predictor).",
    "Intervals are 95% t-intervals over worlds (seeds averaged within a world); differences against random are "
    "paired within a world, each win count has an exact sign test, and Holm's correction covers every table.",
)


def compare(config: CompareConfig, progress: bool = True, stop: Any = None, log: Callable[[str], None] = print) -> Path:
    """Run (or resume) the comparison; returns the path of report.md.

    ``stop`` is a flag the caller's signal handler sets (:func:`physlearn.runs.graceful_stop`); when it is set, or a
    stage reports that a signal stopped it, :class:`~physlearn.experiments.stages.JobStopped` is raised and nothing
    after that stage runs.
    """
    validate(config)
    root = config.root
    root.mkdir(parents=True, exist_ok=True)
    save_config(config, root / "config.yaml")
    worlds = held_out_worlds(config.worlds, config.world_seed)
    write_text(root / "worlds.json", json.dumps(worlds))
    if not config.serial:
        init_ray(config.active.rollout.num_cpus, config.active.rollout.address)
    log(f"held-out worlds: {len(worlds)}")
    log("stage: predictor pre-training (skipped when done)")
    predictor = pretrain_predictor(config, worlds, progress, stop)
    needs_agent = any(m in AGENT_METHODS for m in config.methods)
    log("stage: catch pre-training (skipped when done)" if needs_agent else "stage: catch pre-training not needed")
    agent = pretrain_agent(config, progress, stop) if needs_agent else ""
    check_stop(stop, "catch pre-training")
    units = unit_configs(config, worlds, predictor, agent)
    log(f"stage: units ({len(units)}; finished ones are kept)")
    curves = _run_units(config, units, progress, stop)
    log("stage: cross-play" + ("" if config.cross_play.enabled else " off (cross_play.enabled: false)"))
    cross_rows = run_cross_play(config, worlds, units, curves, stop, log)
    log("stage: video and report")
    write_curves(root / "curves.jsonl", curves)
    video_unit = next((u for u in units if u.method in CURIOUS_METHODS), None)
    video = record_video(video_unit, config.video_actions, root / "episode.mp4") if video_unit is not None else None
    check_stop(stop, "the video")
    extra = [
        (
            "Loss relative to the start",
            relative_section(root, curves, "relative.png", "test loss / test loss before learning"),
        )
    ]
    cross_play = cross_play_summary(cross_rows, play_columns(config.methods)) if cross_rows else None
    if cross_play is not None:
        extra.append(("Cross-play", cross_play_section(cross_play, _cross_play_how(config))))
    summaries = unit_summaries(config, units)
    for heading, section in (
        ("How much the agents trained", agent_training_section(summaries)),
        ("Behaviour", behaviour_section(summaries)),
        ("World identification", identification_section(summaries, root)),
    ):
        if section is not None:
            extra.append((heading, section))
    notes = [f"Pre-trained predictor: {predictor}; catch agent: {agent or 'none (no method where the agent plays)'}."]
    catch_note = catch_stage_note(config) if agent else None
    notes += [catch_note] if catch_note else []
    report = write_report(
        root,
        curves,
        title=f"Active learning comparison: {config.name}",
        config=config_to_dict(config),
        notes=[*notes, *_NOTES],
        video=str(video) if video else None,
        extra_sections=extra,
    )
    add_unit_records(root, summaries, {"cross_play": cross_play} if cross_play is not None else {})
    return report


def _cross_play_how(config: CompareConfig) -> str:
    settings = config.cross_play
    return (
        f"{settings.trials} trials of {settings.frames_per_trial} frames per unit, {settings.samples or 'all'} windows "
        "of a world's column scored; the agents' RQN at the epsilon of their last frames of experience"
    )


def _run_units(config: CompareConfig, units: list, progress: bool, stop: Any) -> list[Curve]:
    """The units stage with its progress bar; every unit's curve, or JobStopped when some did not finish."""
    curves: list[Curve] = []
    bar = ProgressBar(len(units), "units", "unit", enabled=progress)

    def on_done(curve: Curve) -> None:
        curves.append(curve)
        bar.show(len(curves), last=f"{curve.method} {curve.test_loss[-1]:.4f}")

    run_units(config, units, on_done, stop)
    bar.close()
    order = {(u.method, world_key(u.setup), u.seed): k for k, u in enumerate(units)}
    curves.sort(key=lambda c: order.get((c.method, world_key(c.world), c.seed), len(order)))
    check_stop(stop, "units")
    if len(curves) < len(units):  # cannot happen without a stop; never report on a partial set
        raise RuntimeError(f"{len(units) - len(curves)} of {len(units)} units did not finish")
    return curves
