"""What the comparison's stages share: a completion marker per stage, and one way to stop the whole job.

A marker records the config that made the stage (its keys and their sha256): a finished stage is reused only when
the config asked for is the same, and otherwise refused in one line naming the keys that differ (``--overwrite``
starts the job again). So a predictor pre-trained for 1 epoch is never reported as one of 2.

A key added to a config after a stage was made is missing from that stage's marker. Where the new key's value
asked for does what the code did before the key existed (:data:`ADDED_KEYS`: ``reward.baseline: none`` pays the
signal as it always was), the stage is still this config's and is reused, so a run resumes across the upgrade;
asked for any other value it is refused, as its output was made the old way. A key whose default changed what
the code does (``segments.contacts``, on by default since it was added) is not listed: old stages are refused.

A stage's marker (``done.json`` in its directory) is written only when the stage ran to its budget, so a stage cut
short by Ctrl-C or SIGTERM is never taken as done: the next run resumes it from its last checkpoint. A signal in any
stage raises :class:`JobStopped` (a :class:`physlearn.runs.Stopped`, the one "stopped on request" of every command),
which ends the whole job (no later stage runs, no report is written); the command prints one line and exits with
:data:`physlearn.cli.main.EXIT_STOPPED`.
"""

from __future__ import annotations

import hashlib
import json
import shutil
from collections.abc import Collection
from pathlib import Path
from typing import Any

from physlearn.atomic import write_text
from physlearn.errors import InputError
from physlearn.runs import CONFIG_FILE, LOCK_FILE, Stopped
from physlearn.userfiles import read_json

DONE_FILE = "done.json"
#: The marker's keys for the config that made the stage, and its hash.
STAGE_CONFIG = "config"
STAGE_HASH = "config_sha256"


class JobStopped(Stopped):
    """A signal stopped the job in ``stage``; everything finished so far is kept for the next run."""

    def __init__(self, stage: str):
        self.stage = stage
        super().__init__(f"during {stage}; re-run the same command to resume")

    def __reduce__(self):
        # Rebuilt from the stage, so the exception survives pickling (a unit's stop raised in a Ray task).
        return (type(self), (self.stage,))


def _normal(value: Any) -> Any:
    """``value`` as JSON gives it back (tuples as lists), so a recorded config compares equal to the one asked for."""
    return json.loads(json.dumps(value))


def config_hash(identity: dict[str, Any]) -> str:
    return hashlib.sha256(json.dumps(_normal(identity), sort_keys=True).encode()).hexdigest()


#: Keys added to configs after runs were made with them -> the value that does what the code did before (module
#: doc), matched on the dotted key's last parts: ``reward.baseline`` is the experimenter's (and a judge's
#: ``experimenter.reward.baseline``), ``agent.reward_baseline`` a judge's play stage's agent, ``perceivers`` the
#: perceiving learner's (``learner.segments.perceivers``) and a judge's read stage's (one perceiver, as before),
#: ``agent.skill_repeat`` a judge's agent's (read by the random_skills kind only, added with it), ``question_frame``
#: the experimenter's (and a judge's ``experimenter.question_frame``) and ``agent.question_frame`` a judge's agent's.
ADDED_KEYS: dict[str, Any] = {
    "reward.baseline": "none",
    "agent.reward_baseline": "",
    "perceivers": 1,
    "agent.skill_repeat": 6,
    "question_frame": "none",
    "agent.question_frame": "",
}


def added_as_before(dotted: str, asked: Any) -> bool:
    """Whether ``dotted``, missing from a stage's marker, is an added key asked for at its old behaviour's value."""
    return any((dotted == key or dotted.endswith("." + key)) and asked == value for key, value in ADDED_KEYS.items())


def differing_keys(made: Any, asked: Any, prefix: str = "") -> list[str]:
    """The dotted keys whose values differ between two configs (nested dicts compared key by key; a key the made
    config lacks is no difference where it is an added key asked for as before, :func:`added_as_before`)."""
    if isinstance(made, dict) and isinstance(asked, dict):
        keys = sorted(set(made) | set(asked))
        return [
            d
            for k in keys
            if k in made or not added_as_before(f"{prefix}{k}", asked[k])
            for d in differing_keys(made.get(k), asked.get(k), f"{prefix}{k}.")
        ]
    return [] if made == asked else [prefix.rstrip(".") or "config"]


def check_made_by(directory: str | Path, made: Any, asked: dict[str, Any], what: str) -> None:
    """Refuse (:class:`InputError`) a stage's output in ``directory`` made by another config than ``asked``."""
    if made is None:
        raise InputError(str(directory), f"{what} does not record the config that made it; pass --overwrite to redo it")
    differ = differing_keys(_normal(made), _normal(asked))
    if differ:
        shown = ", ".join(f"{k} (was {_lookup(made, k)!r}, asked {_lookup(asked, k)!r})" for k in differ[:4])
        more = f" and {len(differ) - 4} more" if len(differ) > 4 else ""
        raise InputError(
            str(directory),
            f"{what} was made with another config: {shown}{more}; pass --overwrite to start again",
        )


def _lookup(config: Any, dotted: str) -> Any:
    for part in dotted.split("."):
        if not isinstance(config, dict):
            return None
        config = config.get(part)
    return config


def remade_inputs_only(made: Any, asked: dict[str, Any], inputs: Collection[str]) -> bool:
    """Whether a marker's config ``made`` differs from ``asked`` only in ``inputs`` (dotted keys, each with its
    sub-keys), each recorded in both: what an earlier stage of the same job made, made again since."""
    differ = differing_keys(_normal(made), _normal(asked))
    return bool(differ) and all(
        any(d == key or d.startswith(key + ".") for key in inputs) and _lookup(made, d) is not None for d in differ
    )


def stage_done(
    directory: str | Path, identity: dict[str, Any] | None = None, inputs: Collection[str] = ()
) -> dict[str, Any] | None:
    """The marker of a stage that ran to its budget, or ``None``.

    With ``identity`` (the config the stage is asked for) a marker made by another config is refused
    (:func:`check_made_by`), so a stale stage is never reused. ``inputs`` name the identity's keys that record an
    input rather than a config (a checkpoint's digest): a marker that differs in those only, each recorded, is
    ``None`` too, so the stage is redone. The config asked for is the one that made it; only its input was made
    again (a retrained agent's plays are played again, not refused). A marker that lacks such a key was made
    before the key was recorded, and is refused like any other difference.
    """
    path = Path(directory) / DONE_FILE
    if not path.exists():
        return None
    done = read_json(path, "stage marker")
    if identity is not None:
        made = done.get(STAGE_CONFIG) if isinstance(done, dict) else None
        if made is not None and inputs and remade_inputs_only(made, identity, inputs):
            return None
        check_made_by(directory, made, identity, "this finished stage")
    return done


def mark_stage_done(directory: str | Path, info: dict[str, Any], identity: dict[str, Any] | None = None) -> None:
    """Record that the stage in ``directory`` ran to its budget (with what the next stage needs from it, and the
    config that made it)."""
    if identity is not None:
        info = {**info, STAGE_CONFIG: _normal(identity), STAGE_HASH: config_hash(identity)}
    write_text(Path(directory) / DONE_FILE, json.dumps(info, indent=2) + "\n")


def clear_job(root: Path) -> None:
    """``--overwrite`` on a staged job: remove every stage and report of the run directory (not its lock).

    Only a directory that holds a job's ``config.yaml`` is cleared, so a mistyped ``run_dir`` never empties a folder
    that is not a run.
    """
    if not (root / CONFIG_FILE).exists():
        return
    for path in root.iterdir():
        if path.name == LOCK_FILE or path.name.startswith(f".{LOCK_FILE}."):
            continue
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path)
        else:
            path.unlink()


def check_stop(stop: Any, stage: str) -> None:
    """Raise :class:`JobStopped` if a stop was requested."""
    if stop:
        raise JobStopped(stage)
