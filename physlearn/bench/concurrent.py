"""``physlearn bench concurrent``: the concurrent framework at the experiment's settings, against its own ceiling
and against the dissertation's batch-size-one loop.

What is measured is the concurrent unit of the experiment's config (``--config``, default ``compare``: the
predictor kind ``pretrain.kind`` and size ``pretrain.hidden`` the comparison pre-trains, or the ``--kind`` and
``--width`` given to the bench, and the unit's ``active`` settings: predictor batch
and learning rate, the RQN's ``replay_ratio`` and ``agent.batch_size``, worlds per worker, chunk size, learner
``threads`` and ``device``), so the figure is the speed the comparison's units run at. Every variant counts env
frames per second where every frame is simulated, used in a predictor update (its loss measured before and after,
the loss drop added to the action's reward) and fed to the RQN, which trains from replay at the config's ratio:

* **actor-learner**: :class:`~physlearn.training.active.ActiveTrainer` with 1 and 2 Ray rollout workers and the
  learner in this process, with the config's learner threads and with 2;
* **learner alone** (the ceiling): the same trainer's learner step (``process``: windows, predictor updates,
  intrinsic reward, replay, RQN updates, publishing to an in-process store) timed on chunks played beforehand
  by a worker of the trainer's spec (``worker_spec``, from the builder) in this process, so no rollouts and no
  transport are in the time; ``share`` is actor-learner frames/s over it. Its RQN updates overlap the predictor
  step as the actor-learner's do (``rqn_overlap``). A cProfile of some more learner steps, their RQN updates run
  in the step's own thread (cProfile sees one thread), says where the time goes;
* **batch-size-one** (the dissertation's design, at the same model sizes): one world; per frame one predictor
  step on that frame alone; per action one greedy RQN forward and one RQN update on one transition. It runs
  half its time right before and half right after the main actor-learner variant (1 worker, the config's
  threads), and ``ratio`` is that variant over their mean: on a virtual machine whose speed drifts within a
  minute, loops measured minutes apart differ by more than any change (README, "Speed of the actor-learner
  loop"), and bracketing cancels a drift that is steady over the bracket. ``batch1_drift`` is the after/before
  ratio of the two halves, so a reader sees how much the machine moved meanwhile.

On a shared machine the wall-clock figures measure the neighbours as much as the code, so every variant also
records the CPU seconds its learner's process got per wall second (``learner CPU s per s``); ``share_per_cpu_s``
and ``ratio_per_cpu_s`` compare frames per CPU-second of the learner's process, the figures it would reach with a
core to itself. The actor-learner's CPU includes the transport (waiting on and deserialising chunks).

Deviations from a unit, for a steady-state figure: the predictor and agent start untrained (speed does not
depend on their weights), the RQN starts learning after one chunk (``learn_start``), and the held-out test set
is one trial (its evaluations are not in the time: they are due every ``eval_every`` frames, set beyond the run).
"""

from __future__ import annotations

import cProfile
import dataclasses
import os
import pstats
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from physlearn.agents.dqn import DQNLearner
from physlearn.agents.rqn import RQNActor
from physlearn.bench import print_result, print_table
from physlearn.config import config_to_dict, load_config
from physlearn.config_files import resolve_config_path
from physlearn.devices import resolve_device, set_learner_threads
from physlearn.distributed.workers import RolloutWorker
from physlearn.envs.rewards import extrinsic_reward
from physlearn.errors import InputError
from physlearn.experiments.config import CompareConfig
from physlearn.experiments.units import unit_configs
from physlearn.models.factory import (
    CHECKPOINT_FORMAT,
    KINDS,
    ModelConfig,
    build_predictor,
    checkpoint_tensors,
    describe,
    model_from_checkpoint,
)
from physlearn.models.relational import RelationalConfig
from physlearn.ray_session import init_ray
from physlearn.replay import FrameReplay
from physlearn.runs import load_checkpoint, save_checkpoint
from physlearn.training.active import ActiveConfig, ActiveTrainer
from physlearn.training.intrinsic import OnlinePredictor, action_windows
from physlearn.training.observers import TrainingObserver
from physlearn.world.setups import WorldSetup
from physlearn.world.simulator import BatchedWorlds
from physlearn.world.start_states import sample_start

#: The experiment whose settings are measured when ``--config`` is not given.
DEFAULT_EXPERIMENT = "compare"
#: The method measured: the one where both learners train on every chunk.
METHOD = "concurrent"
#: Learner steps profiled after the ceiling's timed ones.
PROFILED_STEPS = 6
#: Chunks the ceiling plays before it times their learner steps back to back.
CEILING_CHUNKS = 16

#: (row label, module file suffix, function name) of the learner step's parts in the profile table.
PROFILE_PARTS = (
    ("predictor updates (OnlinePredictor.train)", "training/intrinsic.py", "train"),
    ("RQN updates (DQNLearner.update_from_batch)", "agents/dqn.py", "update_from_batch"),
    ("replay sampling (FrameReplay.sample)", "replay/buffer.py", "sample"),
    ("replay writes (FrameReplay.add_chunk)", "replay/buffer.py", "add_chunk"),
    ("training windows (action_windows)", "training/intrinsic.py", "action_windows"),
    ("intrinsic rewards (intrinsic_rewards)", "training/intrinsic.py", "intrinsic_rewards"),
    ("weight publishing (RQNTrainer.publish)", "agents/trainer.py", "publish"),
    ("backward passes, both learners (Tensor.backward)", "torch/_tensor.py", "backward"),
    ("Adam steps, both learners (Adam.step)", "optim/adam.py", "step"),
)
#: What the profile's total is: one learner step.
STEP = ("training/active.py", "process")


@dataclass
class Settings:
    """The experiment's concurrent unit and the predictor architecture its pre-training gives it."""

    name: str
    unit: ActiveConfig
    model: ModelConfig


@dataclass
class _Mark:
    """What the trainer had done at one moment: wall and CPU time, frames, actions, RQN updates."""

    wall: float
    cpu: float
    frames: int
    actions: int
    updates: int

    @classmethod
    def of(cls, trainer: ActiveTrainer) -> _Mark:
        updates = trainer.agent.updates if trainer.agent is not None else 0
        return cls(time.perf_counter(), time.process_time(), trainer.progress.frames, trainer.counters.actions, updates)


class _SteadyState(TrainingObserver):
    """An observer of the trainer and the loop's stop flag: measures from the first chunk after the RQN's warm-up.

    The chunks before ``learn_start`` carry no RQN updates, so counting them would flatter a short run; the
    measurement runs from the first chunk processed after them to the last one, and the flag stops the loop
    ``seconds`` after it began.
    """

    def __init__(self, seconds: float):
        self.seconds = seconds
        self.first: _Mark | None = None
        self.last: _Mark | None = None

    def on_chunk(self, trainer: ActiveTrainer, chunk, metrics) -> None:
        if self.first is None:
            if trainer.replay.transitions_added >= trainer.config.rqn.learn_start:
                self.first = _Mark.of(trainer)
        else:
            self.last = _Mark.of(trainer)

    def __bool__(self) -> bool:
        return self.first is not None and time.perf_counter() - self.first.wall >= self.seconds


def experiment_settings(
    config: str | None, overrides: list[str], kind: str | None = None, width: int | None = None
) -> Settings:
    """The concurrent unit (world, seed 0) of the experiment config ``config`` (default ``compare``).

    The predictor is the one the comparison pre-trains (``pretrain.kind``, ``pretrain.hidden``,
    ``pretrain.free_motion``), unless ``kind``
    names another; ``width`` sizes a relational one (default: the model's own).
    """
    if kind is not None and kind not in KINDS:
        raise InputError("--kind", f"{kind!r} is not a predictor kind ({', '.join(KINDS)})")
    path = config if config is not None else resolve_config_path(DEFAULT_EXPERIMENT)
    compare = load_config(CompareConfig, path, overrides)
    if METHOD not in compare.methods:
        raise InputError("methods", f"bench concurrent measures the {METHOD} method, which this config leaves out")
    units = unit_configs(compare, [compare.active.setup], predictor="", agent="")
    unit = next(u for u in units if u.method == METHOD)
    model = ModelConfig(kind=kind or compare.pretrain.kind, hidden=compare.pretrain.hidden)
    model.relational = RelationalConfig(
        width=width if width is not None else model.relational.width, free_motion=compare.pretrain.free_motion
    )
    return Settings(name=str(path), unit=unit, model=model)


def fresh_predictor(directory: Path, model_config: ModelConfig | None = None) -> str:
    """An untrained predictor checkpoint of ``model_config`` (default: the default model) in ``directory``."""
    model_config = model_config if model_config is not None else ModelConfig()
    weights = torch.full((4,), 0.25)
    meta = {"format": CHECKPOINT_FORMAT, "model": config_to_dict(model_config), "step": 0}
    tensors = checkpoint_tensors(build_predictor(model_config), weights)
    return str(save_checkpoint(directory / "predictor", tensors, meta))


def actor_learner_overlap(settings: Settings) -> str:
    """``rqn_overlap`` as the actor-learner variants resolve it (``auto``: they have Ray workers, so overlap)."""
    overlap = settings.unit.rqn_overlap
    return "always" if overlap == "auto" else overlap


def bench_config(settings: Settings, predictor: str, run_dir: Path, workers: int, threads: int, serial: bool):
    """The unit's config with the bench's deviations (module doc) and ``workers`` / ``threads``."""
    unit = settings.unit
    r = unit.rollout
    return dataclasses.replace(
        unit,
        run_dir=str(run_dir),
        threads=threads,
        frames=1 << 40,
        eval_every=1 << 40,
        test_trials=1,
        test_samples=100,
        loop=dataclasses.replace(unit.loop, serial=serial, checkpoint_every=0, checkpoint_every_s=0.0, log_every_s=0.0),
        rqn=dataclasses.replace(unit.rqn, learn_start=r.worlds_per_worker * r.chunk_actions),
        predictor=dataclasses.replace(unit.predictor, checkpoint=predictor),
        rollout=dataclasses.replace(r, workers=workers),
    )


def _rqn_figures(updates: int, batch: int, actions: int, seconds: float) -> dict:
    """The RQN's updates per second and sampled transitions per action."""
    return {
        "rqn_updates": updates,
        "rqn_updates_per_s": updates / seconds,
        "rqn_transitions_per_action": updates * batch / max(actions, 1),
    }


def actor_learner(settings: Settings, predictor: str, run_dir: Path, workers: int, threads: int, seconds: float):
    """Frames/s of the whole loop with ``workers`` Ray rollout workers (the learner in this process)."""
    config = bench_config(settings, predictor, run_dir, workers, threads, serial=False)
    steady = _SteadyState(seconds)
    trainer = ActiveTrainer.from_config(config, run=None, observers=[steady])
    trainer.train(stop=steady)
    first, last = steady.first, steady.last
    assert first is not None and last is not None, "the loop stops only after chunks past the warm-up"
    wall = last.wall - first.wall
    return {
        "fps": (last.frames - first.frames) / wall,
        "learner_cpu": (last.cpu - first.cpu) / wall,
        **_rqn_figures(last.updates - first.updates, config.rqn.agent.batch_size, last.actions - first.actions, wall),
    }


class Player:
    """A rollout worker of the trainer's spec in this process, playing chunks for the trainer's learner step with
    its current weights and epsilon (the ceiling's chunks, played before their steps are timed)."""

    def __init__(self, trainer: ActiveTrainer):
        self.trainer = trainer
        trainer.agent.publish()  # the weights the workers of a run start from
        learner_threads = torch.get_num_threads()
        self.worker = RolloutWorker(0, trainer.worker_spec)
        torch.set_num_threads(learner_threads)  # a worker gives its process 1 thread; here the learner's setting stands

    def chunk(self):
        trainer = self.trainer
        return self.worker.sample(trainer.config.rollout.chunk_actions, trainer.epsilon(), *trainer.store.latest())


def warm_up(trainer: ActiveTrainer, player: Player) -> None:
    """Process played chunks until the RQN learns (``learn_start``), its background updates settled."""
    while trainer.replay.transitions_added < trainer.config.rqn.learn_start:
        trainer.process(player.chunk())
    trainer.settle_updates()


@dataclass
class LearnerSteps:
    """What :func:`timed_learner_steps` measured: frames and actions processed, wall and CPU seconds."""

    frames: int
    actions: int
    wall: float
    cpu: float


def timed_learner_steps(trainer: ActiveTrainer, player: Player, n_chunks: int) -> LearnerSteps:
    """``n_chunks`` chunks played first, then their learner steps timed back to back with the updates they owe
    settled in the time: the background updates (``rqn_overlap``) overlap the learner's own work, never a play."""
    chunks = [player.chunk() for _ in range(n_chunks)]
    frames0 = trainer.progress.frames
    began, cpu0 = time.perf_counter(), time.process_time()
    for chunk in chunks:
        trainer.process(chunk)
    trainer.settle_updates()
    wall, cpu = time.perf_counter() - began, time.process_time() - cpu0
    return LearnerSteps(trainer.progress.frames - frames0, sum(c.n_transitions for c in chunks), wall, cpu)


def learner_alone(settings: Settings, predictor: str, run_dir: Path, threads: int, seconds: float):
    """Frames/s of the learner step alone (the ceiling), and a profile of :data:`PROFILED_STEPS` more steps."""
    config = bench_config(settings, predictor, run_dir, 1, threads, serial=True)
    # The actor-learner's learner step: its worker is in this process, but its RQN updates overlap as they do
    # with Ray workers (``rqn_overlap: auto``).
    config = dataclasses.replace(config, rqn_overlap=actor_learner_overlap(settings))
    trainer = ActiveTrainer.from_config(config, run=None)
    player = Player(trainer)
    warm_up(trainer, player)
    updates0 = trainer.agent.updates
    frames, actions, learner_s, cpu_s = 0, 0, 0.0, 0.0
    while learner_s < seconds:
        steps = timed_learner_steps(trainer, player, CEILING_CHUNKS)
        frames, actions = frames + steps.frames, actions + steps.actions
        learner_s, cpu_s = learner_s + steps.wall, cpu_s + steps.cpu
    updates = trainer.agent.updates - updates0
    # cProfile sees only this thread: the profiled steps run their RQN updates in it, so each part is in the table.
    trainer.overlaps = False
    profile = cProfile.Profile()
    for _ in range(PROFILED_STEPS):
        chunk = player.chunk()
        profile.enable()
        trainer.process(chunk)
        profile.disable()
    return {
        "fps": frames / learner_s,
        "learner_cpu": cpu_s / learner_s,
        "fps_per_cpu_s": frames / cpu_s,
        **_rqn_figures(updates, config.rqn.agent.batch_size, actions, learner_s),
        "profile": profile_rows(pstats.Stats(profile), PROFILED_STEPS),
    }


def _cumulative(stats: pstats.Stats, file_suffix: str, name: str) -> float:
    return sum(
        entry[3]
        for (filename, _, function), entry in stats.stats.items()  # type: ignore[attr-defined]
        if function == name and filename.replace(os.sep, "/").endswith(file_suffix)
    )


def profile_rows(stats: pstats.Stats, steps: int) -> list[list]:
    """[part, ms per learner step, % of the step] for :data:`PROFILE_PARTS`, the whole step last."""
    step = _cumulative(stats, *STEP)
    rows = [
        [label, 1e3 * t / steps, 100 * t / step]
        for label, *where in PROFILE_PARTS
        for t in [_cumulative(stats, *where)]
    ]
    return rows + [["one learner step (ActiveTrainer.process)", 1e3 * step / steps, 100.0]]


def batch_one(settings: Settings, predictor: str, seconds: float, seed: int) -> dict:
    """Frames/s of the dissertation's loop: one world, batch 1 per frame and per action, the unit's model sizes."""
    unit = settings.unit
    rng = np.random.default_rng(seed)
    tensors, meta = load_checkpoint(predictor)
    model, weights = model_from_checkpoint(predictor, tensors, meta)
    device = resolve_device(unit.device)
    online = OnlinePredictor(model, weights, lr=unit.predictor.lr, batch_size=1, seed=seed, device=device)
    learner = DQNLearner(unit.rqn.agent, seed=seed, device=device)
    actor = RQNActor(unit.rqn.agent.hidden, seed=seed)
    replay = FrameReplay(100_000, seed=seed)
    worlds = BatchedWorlds(1)
    worlds.reset_worlds([0], [WorldSetup.parse(unit.setup)], [sample_start(rng)])
    obs = worlds.run_opening().astype(np.float32)
    replay.start_streams(0, obs)
    frames = 0
    start, cpu0 = time.perf_counter(), time.process_time()
    while time.perf_counter() - start < seconds:
        action = actor.select_action(obs, epsilon=0.1)
        next_obs = worlds.step_action(action).astype(np.float32)
        inputs, targets, _ = action_windows(obs, next_obs[None], np.ones((1, 1), dtype=bool))
        for k in range(len(inputs)):  # one predictor step per frame, batch 1
            online.train(inputs[k : k + 1], targets[k : k + 1])
        reward, _ = extrinsic_reward(obs[:, -1].astype(np.float64), next_obs[:, -1].astype(np.float64))
        replay.add(0, action, reward.astype(np.float32), next_obs, np.zeros(1, dtype=bool))
        learner.update_from_batch(replay.sample(1))
        actor.network.load_state_dict(learner.get_weights())
        obs = next_obs
        frames += len(inputs)
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu0
    return {"fps": frames / wall, "learner_cpu": cpu / wall, "fps_per_cpu_s": frames / cpu}


def _bracketed(before: dict, after: dict) -> dict:
    """The batch-size-one figures of the two halves around the main variant, averaged (see the module doc)."""
    mean = {key: (before[key] + after[key]) / 2 for key in ("fps", "learner_cpu", "fps_per_cpu_s")}
    return {**mean, "drift": after["fps"] / before["fps"]}


def run(args) -> int:
    seconds = args.seconds if args.seconds is not None else 10.0
    settings = experiment_settings(args.config, args.overrides, args.kind, args.width)
    unit = settings.unit
    threads = unit.threads
    other_threads = 2 if threads == 1 else 1  # the other thread count measured beside the config's
    device = resolve_device(unit.device)
    overlaps = actor_learner_overlap(settings) == "always"
    load_before = os.getloadavg()[0]
    set_learner_threads(threads)
    init_ray(unit.rollout.num_cpus)
    r = unit.rollout
    print(
        f"bench concurrent: {settings.name}'s {METHOD} unit, {seconds:g} s per variant; {describe(settings.model)},"
        f" batch {unit.predictor.batch_size}; RQN hidden {unit.rqn.agent.hidden} batch"
        f" {unit.rqn.agent.batch_size}, replay_ratio {unit.rqn.replay_ratio:g}"
        f" ({unit.rqn.replay_ratio / unit.rqn.agent.batch_size:.3g} updates per action); {r.worlds_per_worker} worlds x"
        f" {r.chunk_actions} actions per chunk; RQN updates overlapping the predictor step:"
        f" {overlaps}; learner on {device}; load average {load_before:.1f}"
    )
    with tempfile.TemporaryDirectory(prefix="physlearn-bench-") as tmp:
        predictor = fresh_predictor(Path(tmp), settings.model)
        rows, results = [], {}
        batch1_before = batch_one(settings, predictor, seconds / 2, args.seed)
        for workers, n_threads in ((1, threads), (2, threads), (1, other_threads)):
            key = (workers, n_threads)
            results[key] = actor_learner(settings, predictor, Path(tmp) / "run", workers, n_threads, seconds)
            rows.append([f"actor-learner, {workers} Ray worker(s), {n_threads} learner thread(s)", results[key]])
            if key == (1, threads):  # the ratio's variant: the batch-size-one loop brackets it
                batch1 = _bracketed(batch1_before, batch_one(settings, predictor, seconds / 2, args.seed))
        ceilings = {
            n: learner_alone(settings, predictor, Path(tmp) / "alone", n, seconds) for n in (threads, other_threads)
        }
        for n, ceiling in ceilings.items():
            rows.append([f"learner alone (no rollouts, no transport), {n} thread(s)", ceiling])
        set_learner_threads(threads)
    rows.append(
        ["the dissertation's design: one world, batch 1 per frame and per action (around the first row)", batch1]
    )
    print_table(
        ["loop", "env frames/s", "RQN updates/s", "RQN transitions/action", "learner CPU s per s"],
        [
            [
                label,
                r["fps"],
                *(r.get(k, "-") for k in ("rqn_updates_per_s", "rqn_transitions_per_action", "learner_cpu")),
            ]
            for label, r in rows
        ],
    )
    print(
        f"\nwhere one learner step's time goes ({PROFILED_STEPS} steps under cProfile, {threads} thread(s), the RQN's"
        " updates in the step's own thread):"
    )
    print_table(["part", "ms per step", "% of the step"], ceilings[threads]["profile"])
    main = results[(1, threads)]
    ceiling = ceilings[threads]["fps"]
    # Per CPU-second of the learner's process: what the figures would be with a core to itself (module doc).
    fps_per_cpu_s = main["fps"] / main["learner_cpu"]
    print_result(
        {
            "bench": "concurrent",
            "config": settings.name,
            "device": str(device),
            "threads": threads,
            "predictor_kind": settings.model.kind,
            "predictor_hidden": settings.model.hidden,
            "predictor_width": settings.model.relational.width,
            "predictor_batch": unit.predictor.batch_size,
            "rqn_batch": unit.rqn.agent.batch_size,
            "replay_ratio": unit.rqn.replay_ratio,
            "rqn_overlap": overlaps,
            "fps": round(main["fps"], 1),
            "ceiling_fps": round(ceiling, 1),
            "share": round(main["fps"] / ceiling, 3),
            "ceiling_fps_per_cpu_s": round(ceilings[threads]["fps_per_cpu_s"], 1),
            "learner_cpu_per_s": round(main["learner_cpu"], 3),
            "share_per_cpu_s": round(fps_per_cpu_s / ceilings[threads]["fps_per_cpu_s"], 3),
            "fps_2_workers": round(results[(2, threads)]["fps"], 1),
            f"fps_{other_threads}_threads": round(results[(1, other_threads)]["fps"], 1),
            f"ceiling_fps_{other_threads}_threads": round(ceilings[other_threads]["fps"], 1),
            "rqn_transitions_per_action": round(main["rqn_transitions_per_action"], 2),
            "rqn_updates_per_s": round(main["rqn_updates_per_s"], 1),
            "batch1_fps": round(batch1["fps"], 1),
            "batch1_drift": round(batch1["drift"], 3),
            "ratio": round(main["fps"] / batch1["fps"], 2),
            "ratio_per_cpu_s": round(fps_per_cpu_s / batch1["fps_per_cpu_s"], 2),
            "load_average": [round(load_before, 1), round(os.getloadavg()[0], 1)],
        }
    )
    return 0
