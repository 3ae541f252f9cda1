"""The comparison's units: one (method, world, seed) each, run wherever Ray puts them, kept on the driver.

A unit is a :class:`UnitTask` built on the driver: its active-learning config, its starting checkpoints as bytes
(the pre-trained predictor and catch agent) and, for a unit stopped earlier, its files so far. It runs in a
temporary directory on whatever node executes it, as a Ray task (``parallel_units > 1``, through
:func:`physlearn.ray_session.bounded_map`) or in this process (``parallel_units: 1``): the same function,
:func:`run_unit`, either way. It sends back a :class:`UnitResult`: its curve, a summary and every file of its run
directory (checkpoint, TensorBoard events with the unit's hparams, metrics). The driver writes those into
``<run>/units/<method>/world<k>_seed<s>/`` (:class:`UnitStore`), the curve last, so a unit counts as finished only
when its curve on the driver reaches the budget, and a re-run finds every finished unit there whichever node ran it.
"""

from __future__ import annotations

import dataclasses
import json
import tempfile
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from torch.utils.tensorboard.summary import hparams

from physlearn.atomic import write_bytes, write_text
from physlearn.config import config_from_dict, config_to_dict, save_config, upgrade_keys
from physlearn.devices import ray_gpu_request
from physlearn.evaluation.curves import Curve, curve_json, parse_curve, world_key
from physlearn.experiments.config import CompareConfig
from physlearn.experiments.stages import check_made_by
from physlearn.methods import METHOD_SPECS
from physlearn.ray_session import bounded_map
from physlearn.runs import CHECKPOINT_DIR, CONFIG_FILE, Run, prepare_run
from physlearn.training.active import CURVE_FILE, ActiveConfig, ActiveTrainer
from physlearn.userfiles import read_bytes, read_text, read_yaml

UNITS_DIR = "units"
SUMMARY_FILE = "summary.json"
#: Files of a unit's directory that travel with it: everything but what the node regenerates (the world's test
#: set) and what the driver writes itself (its own config, summary and curve).
_LOCAL_ONLY = ("world_test",)
_DRIVER_WRITTEN = (CONFIG_FILE, SUMMARY_FILE, CURVE_FILE)
_LATEST = f"{CHECKPOINT_DIR}/latest.pt"
#: The trainer's records that go into a unit's summary beside its scalars (counts, reason, losses).
_SUMMARY_RECORDS = (
    "behaviour",
    "intrinsic_by_loop",
    "identification_regret",
    "judgement_accuracy",
    "ideal_judgement_accuracy",
    "identification_uncertainty",
    "headroom_world_specific",
)


@dataclass
class CheckpointBytes:
    """A checkpoint pair (``.pt`` tensors, ``.json`` metadata) as bytes, to send where its path does not exist."""

    tensors: bytes
    meta: bytes

    @classmethod
    def read(cls, path: str | Path) -> CheckpointBytes:
        pt = Path(path).with_suffix(".pt")
        return cls(read_bytes(pt, "checkpoint"), read_bytes(pt.with_suffix(".json"), "checkpoint metadata"))

    def write(self, base: Path) -> str:
        """Write the pair as ``base.pt`` and ``base.json``; returns the ``.pt`` path."""
        write_bytes(base.with_suffix(".json"), self.meta)
        return str(write_bytes(base.with_suffix(".pt"), self.tensors))


@dataclass
class UnitTask:
    """Everything a unit needs, with no path of the driver's in it.

    Fields:
      name: the unit's directory under ``units/`` (``<method>/world<k>_seed<s>``), how the driver files the result.
      config: the unit's :class:`ActiveConfig` as a dict; its run directory and checkpoint paths are set where it
        runs.
      predictor: the pre-trained predictor it starts from.
      agent: the catch agent it starts from (``None``: the RQN starts from scratch).
      files: the unit's directory so far on the driver, relative path -> bytes (a stopped unit's checkpoint and
        logs; empty for a fresh unit).
    """

    name: str
    config: dict[str, Any]
    predictor: CheckpointBytes
    agent: CheckpointBytes | None
    files: dict[str, bytes]


@dataclass
class UnitResult:
    """What a unit sends back: its curve (finished or not), a summary and its run directory's files."""

    name: str
    curve: Curve
    finished: bool
    summary: dict[str, Any]
    files: dict[str, bytes]


def unit_name(method: str, world_index: int, seed: int) -> str:
    return f"{method}/world{world_index:02d}_seed{seed}"


def unit_configs(config: CompareConfig, worlds: Sequence[list[Any]], predictor: str, agent: str) -> list[ActiveConfig]:
    """Every (world, seed, method) unit's config, on the driver's paths (its run directory under ``units/``)."""
    serial = config.serial or config.parallel_units > 1
    units = []
    for k, world in enumerate(worlds):
        for seed in range(config.seeds):
            for method in config.methods:
                unit = dataclasses.replace(
                    config.active,
                    method=method,
                    setup=list(world),
                    seed=seed,
                    run_dir=str(config.root / UNITS_DIR / unit_name(method, k, seed)),
                    loop=dataclasses.replace(config.active.loop, serial=serial),
                    agent_checkpoint=agent,
                    predictor=dataclasses.replace(config.active.predictor, checkpoint=predictor),
                )
                field = METHOD_SPECS[method].intrinsic_field
                if field is not None:
                    unit.intrinsic = dataclasses.replace(getattr(config, field))
                units.append(unit)
    return units


# -- where a unit runs ------------------------------------------------------------------------


def run_unit(task: UnitTask, stop: Any = None) -> UnitResult:
    """Run one unit to its budget (resuming from the files it brings) in a temporary directory of this node.

    With ``stop`` set (Ctrl-C, SIGTERM in this process) the unit writes a checkpoint and returns early, unfinished.
    """
    with tempfile.TemporaryDirectory(prefix="physlearn-unit-") as temp:
        run_dir = Path(temp) / "run"
        for relative, data in task.files.items():
            write_bytes(run_dir / relative, data)
        start = Path(temp) / "start"
        unit = config_from_dict(ActiveConfig, task.config)
        unit.run_dir = str(run_dir)
        unit.predictor.checkpoint = task.predictor.write(start / "predictor")
        unit.agent_checkpoint = task.agent.write(start / "agent") if task.agent is not None else ""
        run, checkpoint = prepare_run(unit, resume=(run_dir / _LATEST).exists())
        result = ActiveTrainer.from_config(unit, run, resume_from=checkpoint).train(stop=stop)
        curve = Curve.from_dict({"method": unit.method, "world": list(unit.setup), "seed": unit.seed, **result.curve})
        finished = curve.frames[-1] >= unit.frames
        if finished:
            write_hparams(run, unit, curve)
        run.close()
        flat = result.to_dict()
        summary = {k: v for k, v in flat.items() if k in _SUMMARY_RECORDS or isinstance(v, (bool, int, float, str))}
        return UnitResult(task.name, curve, finished, summary, directory_files(run_dir))


def write_hparams(run: Run, unit: ActiveConfig, curve: Curve) -> None:
    """The unit's TensorBoard hparams (method, world, seed) with its final losses as the metrics, in its own events
    file, so TensorBoard's HPARAMS tab lists every unit of a comparison side by side."""
    metrics = {"hparam/final_test_loss": curve.test_loss[-1]}
    if curve.free_flight_loss is not None:
        metrics["hparam/final_free_flight_loss"] = curve.free_flight_loss[-1]
    values = {"method": unit.method, "world": world_key(unit.setup), "seed": unit.seed}
    writer = run.writer
    if writer is None:
        return
    for summary in hparams(values, metrics):
        writer.file_writer.add_summary(summary, curve.frames[-1])
    for tag, value in metrics.items():
        writer.add_scalar(tag, value, curve.frames[-1])


def directory_files(root: Path) -> dict[str, bytes]:
    """Every file under ``root`` that travels with a unit, relative path -> bytes."""
    files = {}
    for path in sorted(root.rglob("*")):
        relative = path.relative_to(root)
        if path.is_file() and relative.parts[0] not in _LOCAL_ONLY and relative.as_posix() not in _DRIVER_WRITTEN:
            files[relative.as_posix()] = path.read_bytes()
    return files


# -- the driver's side ------------------------------------------------------------------------


class UnitStore:
    """The units' directories in the driver's run directory: what is finished, what a unit brings, what it sent."""

    def __init__(self, config: CompareConfig):
        self.root = config.root / UNITS_DIR

    def check_config(self, unit: ActiveConfig) -> None:
        """Refuse a finished unit that an earlier run made with another config (its ``config.yaml``).

        A unit stopped before its budget is resumed with the config asked for (a larger budget continues it), as
        a stopped stage is; only a finished one would be reported as the config's result. A ``config.yaml`` written
        before :class:`ActiveConfig` was composed of sections has its old keys read at their new places, so an
        unchanged config is the same config.
        """
        path = Path(unit.run_dir) / CONFIG_FILE
        if path.exists():
            made = upgrade_keys(ActiveConfig, read_yaml(path, "unit config"))
            check_made_by(path.parent, made, config_to_dict(unit), "this unit")

    def finished(self, unit: ActiveConfig) -> Curve | None:
        """The unit's curve if it has run to its budget."""
        path = Path(unit.run_dir) / CURVE_FILE
        if not path.exists():
            return None
        curve = parse_curve(read_text(path), str(path))
        return curve if curve.frames[-1] >= unit.frames else None

    def task(
        self, unit: ActiveConfig, name: str, predictor: CheckpointBytes, agent: CheckpointBytes | None
    ) -> UnitTask:
        directory = Path(unit.run_dir)
        files = directory_files(directory) if directory.exists() else {}
        portable = dataclasses.replace(
            unit, run_dir="", agent_checkpoint="", predictor=dataclasses.replace(unit.predictor, checkpoint="")
        )
        return UnitTask(name, config_to_dict(portable), predictor, agent, files)

    def write(self, unit: ActiveConfig, result: UnitResult) -> None:
        """File a unit's result in its directory; the curve goes last, so a finished curve means a complete unit."""
        directory = Path(unit.run_dir)
        for relative, data in result.files.items():
            write_bytes(directory / relative, data)
        save_config(unit, directory / CONFIG_FILE)
        write_text(directory / SUMMARY_FILE, json.dumps(result.summary, indent=2) + "\n")
        write_text(directory / CURVE_FILE, curve_json(result.curve) + "\n")


def unit_summaries(config: CompareConfig, units: Sequence[ActiveConfig]) -> dict[str, list[dict[str, Any]]]:
    """Each method's finished units' summaries (``summary.json`` on the driver), with the unit's name added."""
    store = UnitStore(config)
    by_method: dict[str, list[dict[str, Any]]] = {}
    for unit in units:
        path = Path(unit.run_dir) / SUMMARY_FILE
        if path.exists():
            summary = json.loads(read_text(path))
            by_method.setdefault(unit.method, []).append(
                {"unit": str(Path(unit.run_dir).relative_to(store.root)), **summary}
            )
    return by_method


def run_units(
    config: CompareConfig,
    units: Sequence[ActiveConfig],
    on_done: Callable[[Curve], None],
    stop: Any = None,
) -> None:
    """Run every unit not finished yet: ``parallel_units`` Ray tasks at once, or one at a time in this process.

    ``on_done`` gets every finished unit's curve (those found on the driver first). With ``stop`` set no new unit
    starts; a unit in this process checkpoints and stops, Ray tasks already running finish; all results are filed.
    """
    store = UnitStore(config)
    names = {unit.run_dir: str(Path(unit.run_dir).relative_to(store.root)) for unit in units}
    finished = {unit.run_dir: store.finished(unit) for unit in units}
    for unit in units:
        if finished[unit.run_dir] is not None:
            store.check_config(unit)  # every unit before any runs: a stale finished unit is refused before work
    pending = []
    for unit in units:
        curve = finished[unit.run_dir]
        if curve is None:
            pending.append(unit)
        else:
            on_done(curve)
    if not pending:
        return
    predictor = CheckpointBytes.read(units[0].predictor.checkpoint)
    agent = CheckpointBytes.read(units[0].agent_checkpoint) if units[0].agent_checkpoint else None
    by_name = {names[u.run_dir]: u for u in pending}

    def tasks() -> Iterator[UnitTask]:
        for unit in pending:
            yield store.task(unit, names[unit.run_dir], predictor, agent)

    if config.parallel_units == 1:
        results: Iterator[UnitResult] = (run_unit(task, stop) for task in tasks() if not stop)
    else:
        gpus = ray_gpu_request(config.active.device, 1 / config.parallel_units, "active.device")  # GPU learners ask
        results = bounded_map(run_unit, tasks(), config.parallel_units, stop=lambda: bool(stop), max_retries=1, **gpus)
    for result in results:
        store.write(by_name[result.name], result)
        if result.finished:
            on_done(result.curve)
