"""Dissertation Figure 6.3's protocol, as written in section 6.4.1, over more worlds, seeds and loops.

Per (world, seed), for ``loops`` loops (chapter 7 asks for more than the dissertation's one):

1. **agent training**: the RQN (the catch agent in loop 1, the last loop's agent after) trains against the frozen
   predictor's loss in the world for ``agent_actions`` actions: the separate framework's agent phase of
   :class:`~physlearn.training.active.ActiveTrainer` (the one actor-learner loop and RQN trainer), whose intrinsic
   reward per chunk is logged and summarised per loop;
2. **recording**: the trained agent plays ``episodes`` episodes of ``episode_actions`` actions (epsilon
   ``record_epsilon``), and the random agent as many, in the world (new start states);
3. **continued training**: a copy of the *active* chain's predictor continues on the agent's recording, a copy of
   the *random* chain's on the random recording, for ``epochs`` epochs (lr, batch as the dissertation's 1e-4 and
   20 by default) with the one predictor trainer (:func:`physlearn.training.pretrain_predictor.train_epoch`), tested
   on the world's held-out test set every ``test_every`` epochs (with the contact loss and rollout errors of
   :mod:`physlearn.training.world_measures`);
4. the next loop's agent trains against the active chain's predictor.

Both chains start from one pre-trained predictor (pre-trained on general data that excludes every world here,
:mod:`physlearn.experiments.pretraining`). The curves (x: epochs over all loops) are compared with the comparison's
statistics (:mod:`physlearn.evaluation.statistics`: world as the unit, sign tests, Holm) in ``report.md``,
``summary.json`` and ``figure_6_3.png``.

Every (world, seed, loop) is a stage with its marker (:mod:`physlearn.experiments.stages`): a re-run skips what is
done; a signal stops the job (:class:`~physlearn.experiments.stages.JobStopped`) after the current stage's
checkpointed part.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from physlearn.agents.random_agent import RandomAgent
from physlearn.agents.rqn import RQNActor
from physlearn.atomic import write_text
from physlearn.config import BUDGET_MAX_EPOCHS, config_to_dict, option, save_config
from physlearn.data.windows import WindowedSamples
from physlearn.envs.episodes import record_frames
from physlearn.evaluation.curves import Curve, world_key, write_curves
from physlearn.evaluation.figures import plot_learning_curves
from physlearn.evaluation.identification_report import identification_section
from physlearn.evaluation.report import write_report
from physlearn.experiments.config import CompareConfig, PretrainStageConfig
from physlearn.experiments.pretraining import held_out_worlds, pretrain_agent, pretrain_predictor
from physlearn.experiments.stages import JobStopped, check_stop, mark_stage_done, stage_done
from physlearn.models.factory import CHECKPOINT_FORMAT, checkpoint_tensors, model_from_checkpoint
from physlearn.runs import Run, load_checkpoint, save_checkpoint
from physlearn.training.active import ActiveConfig, ActiveTrainer
from physlearn.training.intrinsic import IntrinsicConfig
from physlearn.training.observers import TrainingObserver
from physlearn.training.pretrain_predictor import evaluate_loss, train_epoch
from physlearn.training.world_identification import IdentificationConfig, UnitIdentification
from physlearn.training.world_measures import WorldMeasures
from physlearn.training.world_test_set import world_test_set
from physlearn.viz.plots import EPOCHS_LABEL
from physlearn.world.setups import WorldSetup
from physlearn.world.start_states import sample_start

#: The two chains: the curious agent's recordings (named as the comparison's separate framework) and random's.
ACTIVE, RANDOM = "separate", "random"
#: The figure's file in the run directory.
FIGURE = "figure_6_3.png"
#: The dissertation's scale (6.4.1), for the report's list of reductions.
DISSERTATION = {
    "agent training episodes per loop": 2000,
    "recorded episodes per agent": 500,
    "epochs": 50,
    "test every (epochs)": 5,
    "lr": 1e-4,
    "batch": 20,
    "loops": 1,
    "worlds": 2,
    "seeds": 1,
}


@dataclass
class Figure63Config:
    name: str = option("figure_6_3", "the run's name: it writes runs/<name>/ (unless run_dir is set)")
    run_dir: str = option("", "run directory ('' = runs/<name>)")
    held_out_worlds: int = option(
        1, "random held-out worlds (with forces) beside the dissertation's two experiment worlds", min=0, max=3643
    )
    world_seed: int = option(2024, "random seed choosing the held-out worlds (the comparison's default)")
    seeds: int = option(2, "random seeds per world", min=1)
    loops: int = option(
        3, "loops of (agent training, recording, continued training); the dissertation ran 1", min=1, max=1000
    )
    agent_actions: int = option(
        2000,
        "actions (all worlds) the RQN trains against the frozen predictor per loop (dissertation: 2000 episodes)",
        min=1,
    )
    agent_worlds: int = option(16, "worlds the RQN plays side by side while it trains", min=1)
    agent_batch: int = option(128, "the RQN's minibatch while it trains", min=1)
    replay_ratio: float = option(
        12.8, "sampled transitions per action (12.8 at batch 128: an RQN update every 10 actions)", min=0.0
    )
    target_update_every: int = option(10, "RQN updates between target-network copies", min=1)
    episodes: int = option(4, "episodes recorded per agent and loop (dissertation: 500)", min=1)
    episode_actions: int = option(100, "actions per recorded episode (5 frames each; a trial is 359)", min=2)
    record_epsilon: float = option(0.05, "epsilon of the trained agent while recording", min=0.0, max=1.0)
    epochs: int = option(10, "epochs of continued training per loop (dissertation: 50)", min=1, max=BUDGET_MAX_EPOCHS)
    test_every: int = option(2, "epochs between test-loss evaluations (dissertation: 5)", min=1)
    lr: float = option(1e-4, "Adam learning rate of the continued training (dissertation: 1e-4)", min=0.0)
    batch_size: int = option(20, "minibatch of the continued training (dissertation: 20)", min=1)
    test_trials: int = option(4, "held-out test trials per world", min=1)
    test_samples: int = option(2000, "test windows scored at each test", min=1)
    test_rollouts: int = option(32, "open-loop rollouts scored at each test", min=0)
    catch_agent: bool = option(True, "start the RQN from the catch agent (pre-trained, or pretrain.agent_checkpoint)")
    intrinsic: IntrinsicConfig = option(
        IntrinsicConfig(kind="loss", lambda_free=1.0, lambda_held=1.5, extrinsic_weight=0.0),
        "the agent's reward: the frozen predictor's loss alone (as the comparison's separate framework)",
    )
    pretrain: PretrainStageConfig = option(
        PretrainStageConfig(
            train_trials=40, test_trials=10, epochs=2, epoch_samples=30000, batch_size=64, hidden=64, catch_minutes=1.0
        ),
        "pre-training of the predictor and catch agent (the comparison's stage, smaller)",
    )
    agent_hidden: int = option(64, "the RQN's hidden size (as the catch agent's)", min=1)
    identification: IdentificationConfig = option(
        IdentificationConfig(),
        "conditioned predictors (pretrain.conditioned): each chain's z inferred from its recording's first episode, "
        "the continued training and its tests with that z, and identification measured on it",
    )

    @property
    def root(self) -> Path:
        return Path(self.run_dir or f"runs/{self.name}")

    def reductions(self) -> list[str]:
        """Every reduction of scale against the dissertation, as sentences for the report."""
        ours = {
            "agent training episodes per loop": f"{self.agent_actions} actions (about "
            f"{self.agent_actions / 359:.3g} trial-length episodes)",
            "recorded episodes per agent": f"{self.episodes} of {self.episode_actions} actions",
            "epochs": self.epochs,
            "test every (epochs)": self.test_every,
            "lr": self.lr,
            "batch": self.batch_size,
            "loops": self.loops,
            "worlds": 2 + self.held_out_worlds,
            "seeds": self.seeds,
        }
        return [f"{key}: dissertation {DISSERTATION[key]}, here {ours[key]}" for key in DISSERTATION]


def _compare_config(config: Figure63Config) -> CompareConfig:
    """The comparison config whose pre-training stages this protocol reuses (same directories under the root)."""
    cmp = CompareConfig(
        name=config.name,
        run_dir=str(config.root),
        worlds=2 + config.held_out_worlds,
        world_seed=config.world_seed,
        serial=True,
        parallel_units=1,
        pretrain=dataclasses.replace(config.pretrain),
    )
    cmp.active.rqn.agent.hidden = config.agent_hidden
    return cmp


# -- one loop's parts -------------------------------------------------------------------------


class AgentPhase(TrainingObserver):
    """Watches the separate framework's first agent phase: counts its rewarded chunks, keeps its record (the
    intrinsic reward's quarter means, the probe returns) and ends the run when the phase ends."""

    def __init__(self) -> None:
        self.chunks = 0
        self.record: dict[str, float] | None = None

    def on_rewards(self, trainer, phase, chunk, intrinsic) -> None:
        if phase.agent_learns:
            self.chunks += 1

    def on_phase_end(self, trainer, phase, record) -> None:
        if phase.agent_learns:
            self.record = record
            trainer.request_stop("agent phase")


def train_agent(
    config: Figure63Config,
    world: list,
    seed: int,
    predictor: str,
    agent: str,
    run_dir: Path,
    stop: Any,
    test_dir: Path | None = None,
) -> tuple[dict, dict]:
    """The separate framework's agent phase against the frozen ``predictor``; returns (the RQN's learner state,
    the intrinsic reward's mean over the first and last quarter of the phase's chunks)."""
    active = ActiveConfig(
        method="separate",
        setup=list(world),
        seed=seed,
        run_dir=str(run_dir),
        agent_checkpoint=agent,
        test_trials=1,
        test_samples=100,
        test_dir=str(test_dir or ""),  # the unit's own test set, not a new one per loop
        test_rollouts=0,
        oracle=False,
        intrinsic=dataclasses.replace(config.intrinsic),
    )
    # replace, not a fresh LoopConfig: any later change of ActiveConfig's loop defaults carries over here too
    active.loop = dataclasses.replace(active.loop, serial=True, log_every=256, log_every_s=0.0, checkpoint_every_s=0.0)
    active.identification.enabled = False  # the agent phase trains no predictor (chains infer z when they continue)
    active.rqn.learn_start = max(config.agent_batch, min(2000, config.agent_actions // 4))
    active.rqn.agent.hidden = config.agent_hidden
    active.rqn.agent.batch_size = config.agent_batch
    active.rqn.agent.target_update_every = config.target_update_every
    active.rqn.replay_ratio = config.replay_ratio
    active.predictor.checkpoint = predictor
    active.separate.agent_actions_per_loop = config.agent_actions
    active.rollout.worlds_per_worker = config.agent_worlds
    run = Run(run_dir, tensorboard=False)
    phase = AgentPhase()
    trainer = ActiveTrainer.from_config(active, run, observers=[phase])
    result = trainer.train(stop=stop)
    run.close()
    if result.reason == "stopped" or stop or phase.record is None:
        raise JobStopped("agent training")
    record = phase.record
    intrinsic = {
        # the return on fixed probe worlds before and after the phase (ActiveTrainer's measurement): the phase's own
        # reward per action falls with the trials' openings whatever the agent learns, this one does not
        "return_before": record.get("return_before"),
        "return_after": record.get("return_after"),
        "first_quarter": record["start"],
        "last_quarter": record["end"],
        "chunks": phase.chunks,
        "updates": result.counters.updates,
        "target_copies": result.counters.target_copies,
        "agent_actions": int(record["actions"]),
    }
    return trainer.agent.get_state(), intrinsic


def record(policy, world: list, config: Figure63Config, seed: int, epsilon: float) -> np.ndarray:
    """``episodes`` recorded episodes (N, 5 + 5 episode_actions, 22) of ``policy`` in ``world``, new starts each."""
    rng = np.random.default_rng(np.random.SeedSequence([seed, 63]))
    trials = [
        record_frames(policy, world, sample_start(rng), config.episode_actions, epsilon, seed + k)
        for k in range(config.episodes)
    ]
    return np.stack(trials).astype(np.float32)


class TestSet:
    """The world's held-out test set and its measures, scored for a model."""

    def __init__(self, config: Figure63Config, world: list, seed: int, directory: Path, weights: torch.Tensor):
        self.world = list(world)
        self.headroom: dict[str, float] | None = None
        self.samples, self.index, free = world_test_set(world, config.test_trials, config.test_samples, seed, directory)
        self.weights = weights
        self.measures = WorldMeasures(world, self.samples, self.index, free, weights, config.test_rollouts, seed)

    def identify(self, config: IdentificationConfig, model, weights: torch.Tensor, trial: np.ndarray) -> dict:
        """A conditioned ``model``'s world inferred from one recorded ``trial`` (its world then set to that z), and
        the unit summary's identification keys; empty (nothing set) for an unconditioned model."""
        if not (config.enabled and getattr(model, "conditioned", False)):
            return {}
        windows = self.samples.batch(self.index)
        tracker = UnitIdentification(
            config, model, weights, WorldSetup.parse(self.world), windows, headroom=self.headroom
        )
        self.headroom = tracker.record["headroom"]  # the same test windows for every chain and loop
        tracker.observe_trial(trial)
        return tracker.summary()

    def score(self, model) -> dict[str, Any]:
        return {
            "test_loss": evaluate_loss(model, self.samples, self.index, self.weights),
            **self.measures.of_model(model),
        }


def continue_training(
    config: Figure63Config, checkpoint: str, recorded: np.ndarray, test: TestSet, seed: int, out: Path, stop: Any
) -> tuple[str, list[dict[str, Any]]]:
    """A copy of the predictor at ``checkpoint`` trained ``epochs`` epochs on ``recorded``, tested every
    ``test_every`` epochs (epoch 0 is the loop's start); returns (its checkpoint, the tests)."""
    tensors, meta = load_checkpoint(checkpoint)
    model, weights = model_from_checkpoint(checkpoint, tensors, meta)
    torch.manual_seed(seed)
    optimizer = torch.optim.Adam(model.parameters(), lr=config.lr)
    samples = WindowedSamples(recorded)
    identified = test.identify(config.identification, model, weights, recorded[0])  # conditioned models: z set
    tests = [{"epoch": 0, **test.score(model)}]
    for epoch in range(1, config.epochs + 1):
        order = samples.epoch_order(np.random.default_rng(np.random.SeedSequence([seed, epoch])))
        train_epoch(model, optimizer, samples, order, config.batch_size, weights, stop)
        if stop:
            raise JobStopped("continued predictor training")
        if epoch % config.test_every == 0 or epoch == config.epochs:
            tests.append({"epoch": epoch, **test.score(model)})
    saved = {**meta, "format": meta.get("format", CHECKPOINT_FORMAT), "step": int(meta.get("step", 0)) + 1}
    path = save_checkpoint(out, checkpoint_tensors(model, weights, optimizer), saved)
    if identified:
        tests[0]["identification"] = identified
    return str(path), tests


# -- the protocol -----------------------------------------------------------------------------


def unit_loops(
    config: Figure63Config, world_index: int, world: list, seed: int, predictor: str, agent: str, stop: Any
) -> list[dict[str, Any]]:
    """Every loop of one (world, seed), each a stage skipped when done; returns the loops' records."""
    root = config.root / "units" / f"world{world_index:02d}_seed{seed}"
    chains = {ACTIVE: predictor, RANDOM: predictor}
    agent_path = agent
    records = []
    test = None
    for loop in range(1, config.loops + 1):
        directory = root / f"loop{loop}"
        done = stage_done(directory)
        if done is None:
            check_stop(stop, f"loop {loop} of world {world_index} seed {seed}")
            weights = model_from_checkpoint(predictor, *load_checkpoint(predictor))[1]
            test = test or TestSet(config, world, seed, root / "world_test", weights)
            state, intrinsic = train_agent(
                config,
                world,
                seed + 1000 * loop,
                chains[ACTIVE],
                agent_path,
                directory / "agent",
                stop,
                root / "world_test",
            )
            agent_out = str(save_checkpoint(directory / "agent_state", state, {"kind": "physlearn.figure_6_3.agent"}))
            actor = RQNActor(config.agent_hidden, seed=seed)
            actor.network.load_state_dict(state["network"])
            sets = {
                ACTIVE: record(actor, world, config, seed + 7 * loop, config.record_epsilon),
                RANDOM: record(RandomAgent(seed + 7 * loop), world, config, seed + 7 * loop, 1.0),
            }
            done = {"loop": loop, "agent": agent_out, "intrinsic": intrinsic, "chains": {}}
            for chain, recorded in sets.items():
                path, tests = continue_training(
                    config, chains[chain], recorded, test, seed + loop, directory / f"predictor_{chain}", stop
                )
                done["chains"][chain] = {
                    "checkpoint": path,
                    "tests": tests,
                    "windows": int(len(WindowedSamples(recorded))),
                }
            mark_stage_done(directory, done)
        chains = {chain: done["chains"][chain]["checkpoint"] for chain in (ACTIVE, RANDOM)}
        agent_path = done["agent"]
        records.append(done)
    return records


def curves_of(config: Figure63Config, world: list, seed: int, loops: list[dict[str, Any]]) -> list[Curve]:
    """The two chains' test curves over all loops (x: epochs of continued training so far)."""
    curves = []
    for chain in (ACTIVE, RANDOM):
        points: list[dict[str, Any]] = []
        for k, loop in enumerate(loops):
            for test in loop["chains"][chain]["tests"]:
                if k > 0 and test["epoch"] == 0:
                    continue  # the loop's start is the last loop's end
                points.append({**test, "epoch": k * config.epochs + test["epoch"]})
        rollout = {h: [p["rollout_error_m"][h] for p in points] for h in points[0]["rollout_error_m"]}
        curves.append(
            Curve(
                chain,
                list(world),
                seed,
                [p["epoch"] for p in points],
                [p["test_loss"] for p in points],
                contact_loss=[p["contact_loss"] for p in points],
                rollout_error_m=rollout or None,
            )
        )
    return curves


def _intrinsic_section(rows: list[tuple[str, int, dict[str, Any]]]) -> str:
    header = (
        "| world | seed | loop | intrinsic reward per action: first quarter | last quarter | probe return before "
        "| after | RQN updates | target copies |"
    )
    lines = [header, "|---|---|---|---|---|---|---|---|---|"]
    rises = []
    for world, seed, loop in rows:
        i = loop["intrinsic"]
        cells = [_number(i.get(key)) for key in ("first_quarter", "last_quarter", "return_before", "return_after")]
        if i.get("return_before") is not None and i.get("return_after") is not None:
            rises.append(i["return_after"] > i["return_before"])
        lines.append(
            f"| `{world}` | {seed} | {loop['loop']} | {' | '.join(cells)} | {i['updates']} | {i['target_copies']} |"
        )
    rose = f" The probe return rose in {sum(rises)} of {len(rises)} agent phases." if rises else ""
    return (
        "The agent's mean intrinsic reward (the frozen predictor's loss times lambda) per action, over the first and "
        "the last quarter of each loop's agent training, and its intrinsic return on fixed probe worlds (the same "
        "start states, the play epsilon) before and after the phase. The per-action reward falls with the trials' "
        "openings whatever the agent learns; a rise of the probe return says the agent learnt to find what the "
        "predictor gets wrong." + rose + "\n\n" + "\n".join(lines)
    )


def _number(value: float | None) -> str:
    return "n/a" if value is None else f"{value:.4g}"


def figure_6_3(
    config: Figure63Config, progress: bool = True, stop: Any = None, log: Callable[[str], None] = print
) -> Path:
    """Run (or resume) the protocol; returns the path of report.md."""
    root = config.root
    root.mkdir(parents=True, exist_ok=True)
    save_config(config, root / "config.yaml")
    cmp = _compare_config(config)
    worlds = held_out_worlds(cmp.worlds, config.world_seed)
    write_text(root / "worlds.json", json.dumps(worlds))
    log("stage: predictor pre-training (skipped when done)")
    predictor = pretrain_predictor(cmp, worlds, progress, stop)
    log("stage: catch pre-training (skipped when done)" if config.catch_agent else "stage: no catch agent")
    agent = pretrain_agent(cmp, progress, stop) if config.catch_agent else ""
    check_stop(stop, "catch pre-training")
    curves: list[Curve] = []
    intrinsic_rows = []
    identified: dict[str, list[dict[str, Any]]] = {}
    for k, world in enumerate(worlds):
        for seed in range(config.seeds):
            log(f"unit: world {k} {world_key(world)} seed {seed}")
            loops = unit_loops(config, k, world, seed, predictor, agent, stop)
            curves.extend(curves_of(config, world, seed, loops))
            intrinsic_rows.extend((world_key(world), seed, loop) for loop in loops)
            for loop in loops:
                for chain, record in loop["chains"].items():
                    if record["tests"][0].get("identification"):
                        identified.setdefault(chain, []).append(record["tests"][0]["identification"])
    write_curves(root / "curves.jsonl", curves)
    notes = [
        f"Pre-trained predictor: {predictor}; catch agent: {agent or 'none (the RQN starts from scratch)'}.",
        "x axis: epochs of continued training over all loops: loop k's epochs follow "
        "loop k-1's; each loop's chains continue from their own end of the last loop.",
        f"'{ACTIVE}' is the curious agent's recordings (the separate framework), '{RANDOM}' the random agent's.",
        "Reductions of scale against the dissertation (6.4.1): " + "; ".join(config.reductions()) + ".",
    ]
    plot_learning_curves(
        curves,
        root / FIGURE,
        title="Test loss per epoch: curious vs random recordings",
        methods=(ACTIVE, RANDOM),
        xlabel=EPOCHS_LABEL,
    )
    figure = (
        f"![Figure 6.3's counterpart]({FIGURE})\n\nTest loss on the world's held-out trials against epochs of "
        "continued training, mean and 95% band over worlds (each world's seeds averaged first, as in the tables)."
    )
    sections = [
        ("Figure 6.3's counterpart", figure),
        ("Agent training per loop", _intrinsic_section(intrinsic_rows)),
    ]
    if identified:  # a conditioned predictor: each chain's z from its recording (units: world x seed x loop)
        sections.append(("World identification", identification_section(identified, root)))
    return write_report(
        root,
        curves,
        title=f"Figure 6.3's protocol: {config.name}",
        x_unit="epochs",
        config=config_to_dict(config),
        notes=notes,
        extra_sections=sections,
    )
