"""The agents a judgement run trains itself: a catch agent, and experimenters, each with no checkpoint given.

Each is a stage ``pretrain/<name>/`` with its marker (:mod:`physlearn.experiments.stages`): a re-run reuses a
finished one, refuses in one line one made by another config, and redoes one cut short (``--overwrite`` redoes all).

* ``pretrain/catch``: the comparison's catch stage (:func:`~physlearn.experiments.pretraining.pretrain_agent`,
  serial, ``catch_actions``), shared by every ``kind: catch`` agent with no checkpoint.
* ``pretrain/<agent>``: an ``experimenter`` agent with no checkpoint, trained by
  :class:`~physlearn.experimenter.train.ExperimenterTrainer` on the run's ``experimenter`` section (the shared
  budget: episodes, episode_actions, epsilon ...) with the agent's ``reward``, ``reward_scale``, ``reward_baseline``
  and ``questions``.
  Its learner is the **judge's own** (:func:`experimenter_learner`): the learner that reads its judgements is the
  one it was curious about. It never trains on the run's held-out worlds (``exclude_setups``) nor on the
  experimenter's own held-out share.

A stage is one job (:class:`PretrainJob`), run where the judge's tasks run (:mod:`physlearn.judge.tasks`): in this
process or as a Ray task of the judge's local runtime, which writes the stage's directory itself (the run directory
is on this machine; the job carries its absolute path). The stopped-on-request flag reaches a job in this process
only; a Ray task runs to its end.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from physlearn.config import config_to_dict
from physlearn.errors import InputError
from physlearn.experimenter.config import ExperimenterConfig
from physlearn.experimenter.frame import NO_FRAME
from physlearn.experimenter.learner import LearnerConfig
from physlearn.experimenter.play import HELD_OUT_RULE
from physlearn.experiments.config import CompareConfig, PretrainStageConfig
from physlearn.experiments.pretraining import catch_stage_config, catch_stage_note, pretrain_agent
from physlearn.experiments.stages import JobStopped, mark_stage_done, stage_done
from physlearn.inference.factory import READING_VERSION
from physlearn.judge.policies import AgentSpec
from physlearn.runs import CHECKPOINT_DIR

if TYPE_CHECKING:  # annotations only: judge.config's validation imports this module
    from physlearn.judge.config import JudgeConfig

PRETRAIN_DIR = "pretrain"
CATCH_STAGE = "catch"
LATEST = "latest.pt"
#: The learner methods an experimenter can be curious about (physlearn.experimenter.learner).
EXPERIMENTER_METHODS = ("observer", "segments")
#: Keys of the experimenter's training config that do not change what it learns (left out of the marker).
_NOT_IDENTITY = ("run_dir", "threads")


@dataclass
class PretrainJob:
    """One training stage: ``kind`` catch (``config`` a :class:`CompareConfig`) or experimenter (an
    :class:`ExperimenterConfig`), its directory, and the config its marker records."""

    name: str
    kind: str
    directory: str
    config: Any
    identity: dict[str, Any]
    #: The checkpoint it leaves, as the run names it (under the run directory as given, so play markers stay put).
    checkpoint: str


def experimenter_learner(config: JudgeConfig) -> LearnerConfig:
    """The judge's learner (``learner`` over ``predictor``) as the experimenter's :class:`LearnerConfig`; an
    :class:`InputError` for a method the experimenter cannot be curious about."""
    method = config.learner.method
    if method not in EXPERIMENTER_METHODS:
        raise InputError(
            "learner.method",
            f"an experimenter agent with checkpoint '' trains against the judge's learner, which must be "
            f"{' or '.join(EXPERIMENTER_METHODS)}, got {method!r}",
        )
    return LearnerConfig(
        method=method,
        checkpoint=config.predictor,
        collisions=False,  # the judge's observer reads no momentum balance (physlearn.inference.build_inference)
        observer=dataclasses.replace(config.learner.observer),
        segments=dataclasses.replace(config.learner.segments),
    )


def experimenter_training(
    config: JudgeConfig, spec: AgentSpec, worlds: list[list[Any]], root: Path
) -> ExperimenterConfig:
    """The training config of experimenter ``spec``: the run's ``experimenter`` section with the agent's reward and
    questions, the judge's learner, the held-out ``worlds`` excluded, its run directory under ``root``."""
    base = config.experimenter
    reward = dataclasses.replace(
        base.reward,
        kind=spec.reward or base.reward.kind,
        scale=spec.reward_scale,
        baseline=spec.reward_baseline or base.reward.baseline,
    )
    return dataclasses.replace(
        base,
        run_dir=str(root / PRETRAIN_DIR / spec.name),
        learner=experimenter_learner(config),
        reward=reward,
        questions=spec.questions,
        question_frame=spec.question_frame or base.question_frame,
        exclude_setups=[list(w) for w in worlds],
        threads=config.threads,
    )


def baseline_note(baseline: str) -> str:
    """The training note's words for a reward baseline: none for ``none``, what was subtracted for ``passive``."""
    return ", less a passive twin's" if baseline == "passive" else ""


def frame_note(frame: str) -> str:
    """The training note's words for a question frame: none for ``none``, what the agent saw for ``canonical``."""
    return "" if frame == NO_FRAME else f" seen in the {frame} puck frame (the asked pair as A, B)"


def training_identity(training: ExperimenterConfig) -> dict[str, Any]:
    """What an experimenter stage depends on: its whole training config but where it is written and its threads,
    and two things the code decides with no config key: the rule that picks the setups it never trains on
    (:data:`~physlearn.experimenter.play.HELD_OUT_RULE`) and the version of the learner's reading code it was paid
    by (:data:`~physlearn.inference.factory.READING_VERSION`). A stage trained under another rule or reading is
    refused, not reused."""
    identity = {k: v for k, v in config_to_dict(training).items() if k not in _NOT_IDENTITY}
    return {**identity, "held_out_rule": HELD_OUT_RULE, "reading_version": READING_VERSION}


def catch_compare_config(config: JudgeConfig, root: Path) -> CompareConfig:
    """The comparison config whose catch stage (under ``root``) the judge runs."""
    compare = CompareConfig(
        name=config.name,
        run_dir=str(root),
        world_seed=config.world_seed,
        serial=True,
        pretrain=PretrainStageConfig(catch_actions=config.catch_actions, catch_minutes=config.catch_minutes),
    )
    compare.active.rqn.agent.hidden = config.catch_hidden
    return compare


def _latest(directory: Path) -> Path:
    return directory / CHECKPOINT_DIR / LATEST


def pretrain_jobs(config: JudgeConfig, worlds: list[list[Any]]) -> tuple[dict[str, str], list[PretrainJob]]:
    """Per agent trained in the run, its checkpoint: those finished already, and the jobs still to run.

    Every finished stage's marker is checked first, so a stage made by another config is refused before any runs.
    """
    root = config.root.resolve()
    done: dict[str, str] = {}
    jobs: list[PretrainJob] = []
    catchers = [s.name for s in config.agents if s.kind == "catch" and s.trained_in_run]
    if catchers:
        compare = catch_compare_config(config, root)
        directory = root / PRETRAIN_DIR / CATCH_STAGE
        checkpoint = str(_latest(config.root / PRETRAIN_DIR / CATCH_STAGE))
        identity = catch_stage_config(compare)
        if stage_done(directory, identity) is not None and _latest(directory).exists():
            done.update(dict.fromkeys(catchers, checkpoint))
        else:
            jobs.extend(PretrainJob(n, "catch", str(directory), compare, identity, checkpoint) for n in catchers[:1])
            done.update(dict.fromkeys(catchers[1:], checkpoint))  # one stage for them all, named by the first
    for spec in config.agents:
        if spec.kind != "experimenter" or not spec.trained_in_run:
            continue
        training = experimenter_training(config, spec, worlds, root)
        identity, directory = training_identity(training), Path(training.run_dir)
        checkpoint = str(_latest(config.root / PRETRAIN_DIR / spec.name))
        if stage_done(directory, identity) is not None and _latest(directory).exists():
            done[spec.name] = checkpoint
        else:
            jobs.append(PretrainJob(spec.name, "experimenter", str(directory), training, identity, checkpoint))
    return done, jobs


def run_pretrain_job(job: PretrainJob, stop: Any = None) -> dict[str, Any]:
    """Train one stage to its budget and mark it done; returns its name and the marker's record."""
    if job.kind == "catch":
        pretrain_agent(job.config, False, stop)
        return {"name": job.name, "kind": job.kind, **stage_done(job.directory)}
    return {"name": job.name, "kind": job.kind, **train_experimenter(job.config, job.identity, stop)}


def train_experimenter(training: ExperimenterConfig, identity: dict[str, Any], stop: Any = None) -> dict[str, Any]:
    """An experimenter trained afresh in ``training.run_dir`` (a stage cut short starts again), its stage marked."""
    from physlearn.experimenter.train import ExperimenterTrainer
    from physlearn.runs import prepare_run

    run, _ = prepare_run(training, resume=False, overwrite=True)
    try:
        result = ExperimenterTrainer(training, run).train(stop=stop)
    finally:
        run.close()
    if result["reason"] == "stopped":
        raise JobStopped(f"experimenter training in {training.run_dir}")
    info = {
        "checkpoint": result["checkpoint"],
        **{k: result[k] for k in ("reason", "episodes", "actions", "updates", "seconds")},
        "cut_by_cap": result["reason"] == "time",
    }
    mark_stage_done(training.run_dir, info, identity)
    return info


def check_names(config: JudgeConfig) -> None:
    """An experimenter trained in the run may not take the catch stage's directory name."""
    for k, spec in enumerate(config.agents):
        if spec.kind == "experimenter" and spec.trained_in_run and spec.name == CATCH_STAGE:
            raise InputError(f"agents[{k}].name", f"{CATCH_STAGE!r} is the catch stage's directory: rename the agent")


def training_notes(config: JudgeConfig) -> list[str]:
    """One sentence per stage the run trained: the catch agent's actions, each experimenter's reward, questions,
    episodes, actions and seconds (from the stages' markers); empty where the run trained none."""
    notes = []
    if any(s.kind == "catch" and s.trained_in_run for s in config.agents):
        note = catch_stage_note(catch_compare_config(config, config.root))
        if note:
            notes.append(note)
    for spec in config.agents:
        if spec.kind != "experimenter" or not spec.trained_in_run:
            continue
        done = stage_done(config.root / PRETRAIN_DIR / spec.name)
        if done is None:
            continue
        training = config.experimenter
        frame = frame_note(spec.question_frame or training.question_frame)
        notes.append(
            f"Experimenter {spec.name}: reward {spec.reward or training.reward.kind} (scale {spec.reward_scale:g}"
            f"{baseline_note(spec.reward_baseline or training.reward.baseline)}), "
            f"questions {spec.questions}{frame}; trained in the run against the judge's learner for {done['episodes']} "
            f"episodes of {training.episode_actions} actions ({done['actions']:,} actions, {done['updates']:,} RQN "
            f"updates, {done['seconds']:g} s), never on these worlds"
            + (", cut by its time cap." if done.get("cut_by_cap") else ".")
        )
    return notes
