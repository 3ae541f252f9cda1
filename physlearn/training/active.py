"""Active learning in one new world: a pre-trained predictor keeps learning from what is played there.

The methods (concurrent, separate, random, passive) are rows of
:data:`~physlearn.methods.METHOD_SPECS`: who plays, the intrinsic signal it is rewarded
with, its phases and who learns in each. On equal budgets of fresh frames (``frames``), all run on
the one actor-learner loop (:mod:`physlearn.training.loop`), with the RQN trainer
(:mod:`physlearn.agents.trainer`) where the agent learns. What active learning adds to the loop:

* the predictor (:class:`~physlearn.training.intrinsic.OnlinePredictor`) trains once on every frame
  of a phase where it learns; elsewhere it only scores them (the separate framework's frozen
  predictor);
* actions of a rewarded phase get ``lambda_r x`` their frames' loss drop (concurrent, 5.2) or loss
  (separate, 5.1) on top of catch and approach;
* the phase cycle (:mod:`physlearn.training.phases`): the separate framework's loops of (a) training
  the RQN against the frozen predictor, (b) playing ``separate.frames_per_loop`` frames with it;
* the learning curve: the loss on the world's held-out test set (:mod:`physlearn.training.world_test_set`)
  every ``eval_every`` frames of experience, with the loss on its *free-flight* and *contact* windows and the
  open-loop rollout errors (:mod:`physlearn.training.world_measures`), and once the oracle's numbers (our
  simulator with the true setup), written to ``curve.json`` (what :mod:`physlearn.experiments.units` gathers);
* where the method's row says ``worlds="random"`` (the ``general`` control arm), the workers draw a random setup
  per episode instead of the unit's world.

Deviation from the dissertation, for equal budgets: every method trains the predictor online, one
pass over each fresh frame (the dissertation re-trained 50 epochs on the separate framework's
recorded episodes). Chapter 7's remedies are options: a larger ``intrinsic.lambda_free/lambda_held``,
separate learning rates (``predictor.lr`` and ``agent.lr``), and an epsilon that restarts when the
intrinsic reward fades (``epsilon_restart``, methods whose row says so).

Interruption: Ctrl-C or SIGTERM writes a last checkpoint (predictor, learner, counters, curve);
``resume`` continues from the latest one with the same counters, as every program of the loop does.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Iterable
from concurrent.futures import Future
from pathlib import Path
from typing import Any

import numpy as np

from physlearn.devices import set_learner_threads
from physlearn.distributed.workers import Chunk
from physlearn.envs.behaviour import BehaviourCounts, chunk_behaviour
from physlearn.errors import InputError
from physlearn.methods import METHODS, Phase
from physlearn.runs import load_checkpoint
from physlearn.training.active_config import (
    ActiveConfig,
    ActiveRolloutConfig,
    EpsilonRestartConfig,
    OnlinePredictorConfig,
    SeparateConfig,
)
from physlearn.training.builder import ActiveParts, build_active
from physlearn.training.intrinsic import action_windows, intrinsic_rewards
from physlearn.training.intrinsic_return import Probe, intrinsic_return
from physlearn.training.knowledge import KNOWLEDGE_COLUMNS, KnowledgeTracker
from physlearn.training.loop import ActorLearnerLoop, LogWindow, LoopParts, Periodic
from physlearn.training.observers import Observers, TrainingObserver
from physlearn.training.phases import ActiveCounters, PhaseCycle, PhaseIntrinsic
from physlearn.training.pretrain_predictor import evaluate_loss
from physlearn.training.results import ActiveResult, AgentCounts
from physlearn.training.world_identification import UnitIdentification, for_unit
from physlearn.training.world_measures import WorldMeasures
from physlearn.training.world_test_set import free_flight, world_test_set
from physlearn.world.setups import WorldSetup

CURVE_FILE = "curve.json"
#: What the per-loop record keeps of the probe's behaviour, before and after the agent phase.
_RETURN_KEYS = ("return_before", "return_after", "return_rise")
PROBE_BEHAVIOUR = ("grabs_per_1000", "holding_fraction", "puck_contacts_per_1000", "mean_puck_speed")
CHECKPOINT_KIND = "physlearn.active"


class ActiveTrainer(LoopParts):
    """One method in one world on the actor-learner loop: predictor, (where the agent learns) RQN trainer, curve.

    Made from its parts (:func:`~physlearn.training.builder.build_active`; :meth:`from_config` builds them and
    resumes), it starts its workers when it trains, and tells its ``observers``
    (:class:`~physlearn.training.observers.TrainingObserver`) what it does."""

    def __init__(self, parts: ActiveParts, run=None, observers: Iterable[TrainingObserver] = ()):
        config = parts.config
        self.config = config
        self.run = run
        self.spec = parts.method
        #: The intrinsic reward with ``auto`` resolved to the method's own signal.
        self.intrinsic = parts.intrinsic
        self.predictor = parts.predictor
        # The agent's trainer publishes its weights wherever the agent plays, and trains where a phase says so.
        self.agent = parts.agent
        self.loop = ActorLearnerLoop(
            config.loop, config.rollout, config.seed, run, trainer=self.agent, store=parts.store
        )
        #: What the rollout workers are; they start when the run trains (:meth:`train`).
        self.worker_spec = parts.worker
        self.observers = Observers(observers)
        #: Whether the RQN's updates overlap the next chunk's predictor step (``rqn_overlap``; :meth:`process`).
        self.overlaps = self.agent is not None and (
            config.rqn_overlap == "always" or (config.rqn_overlap == "auto" and not config.loop.serial)
        )
        #: The updates running in the background since the last chunk (:meth:`settle_updates` waits for them).
        self._paying: Future | None = None
        self.progress = ActiveCounters()
        self.curve: dict[str, Any] = {"frames": [], "test_loss": [], "free_flight_loss": []}
        #: What the frames of experience (phases where the predictor learns) show the player doing.
        self.behaviour = BehaviourCounts()
        #: Per completed agent-training phase of a cycle: its intrinsic reward per action at the start and the end.
        self.intrinsic_by_loop: list[dict[str, float]] = []
        self._phase_intrinsic = PhaseIntrinsic()
        self._phase_updates_at_start = 0
        #: The agent on the probe worlds when the current agent phase began (None: not yet).
        self._return_before: Probe | None = None
        #: The ideal observer on a sample of the played frames: the curve's knowledge columns.
        self.knowledge = KnowledgeTracker(config.knowledge, WorldSetup.parse(config.setup, "setup"))
        if self.knowledge.enabled:
            self.curve.update({column: [] for column in KNOWLEDGE_COLUMNS})
        self.phases = PhaseCycle(self.spec, config.separate, self.progress)
        test = parts.test_set
        self.test_samples, self.test_index, self.free_index = test.samples, test.index, test.free_index
        self.measures = WorldMeasures(
            config.setup,
            self.test_samples,
            self.test_index,
            self.free_index,
            self.predictor.weights,
            config.test_rollouts,
            config.seed,
        )
        #: Made when first used (:attr:`identification`), so a resumed run builds it once, from the resumed curve.
        self._identification: UnitIdentification | None = None
        self.loop.extra_hooks.append(
            Periodic(
                self._evaluate,
                count=lambda: min(self.progress.frames, config.frames),  # no evaluation beyond the budget but the last
                every=config.eval_every,
                first=lambda: (self.curve["frames"][-1] if self.curve["frames"] else 0) + config.eval_every,
            )
        )
        self._last_obs: dict[tuple[int, int], np.ndarray] = {}
        self._low_intrinsic_chunks = 0
        #: Why an observer asked the run to end (:meth:`request_stop`); None: it did not.
        self._stop_requested: str | None = None

    @classmethod
    def from_config(
        cls,
        config: ActiveConfig,
        run=None,
        resume_from: str | Path | None = None,
        observers: Iterable[TrainingObserver] = (),
    ) -> ActiveTrainer:
        """The trainer of ``config``: the learner's threads set, its parts built (the test set in ``run``'s
        directory), resumed from the checkpoint ``resume_from`` if given."""
        set_learner_threads(config.threads)
        parts = build_active(config, run.root if run is not None else None)
        trainer = cls(parts, run, observers)
        if resume_from is not None:
            trainer.resume(resume_from)
        return trainer

    # -- checkpoints ----------------------------------------------------------------------

    def resume(self, path) -> None:
        """Continue from the active-learning checkpoint at ``path`` (before training: the workers then move on from
        the chunks it had played)."""
        assert self.runner is None, "resume before the run trains"
        tensors, meta = load_checkpoint(path)
        if meta.get("kind") != CHECKPOINT_KIND or "predictor" not in tensors:
            raise InputError(str(path), f"is not an active-learning checkpoint (kind {meta.get('kind')!r})")
        if meta.get("method") != self.config.method:
            raise InputError(
                str(path), f"was written by method {meta.get('method')!r}, the config asks for {self.config.method!r}"
            )
        try:
            self.predictor.set_state(tensors["predictor"])
            self.loop.restore(meta["counters"], tensors.get("learner") if self.agent is not None else None)
        except (RuntimeError, KeyError, ValueError) as exc:
            raise InputError(str(path), f"does not match the networks of this config ({type(exc).__name__})") from None
        self.progress.update_from(meta["counters"])
        self.curve = meta["curve"]
        self.behaviour = BehaviourCounts.from_dict(meta.get("behaviour", {}))
        self.intrinsic_by_loop = list(meta.get("intrinsic_by_loop", []))
        self._phase_updates_at_start = self.loop.counters.updates  # a resumed phase's record counts from here

    @property
    def identification(self) -> UnitIdentification:
        """A conditioned predictor's world inferred online from one followed world, its record kept in the curve
        (a resumed run's continues from the resumed curve's)."""
        if self._identification is None:
            self._identification = for_unit(self.config, self.predictor, self.test_samples, self.test_index, self.curve)
        return self._identification

    def save(self, name: str = "latest") -> Path | None:
        if self.run is None:
            return None
        self.settle_updates()
        tensors = {"predictor": self.predictor.get_state()}
        if self.agent is not None:
            tensors["learner"] = self.agent.get_state()
        step = self.progress.frames + self.progress.agent_frames
        meta = self.loop.checkpoint_meta(
            CHECKPOINT_KIND,
            step,
            self.config,
            self.progress.to_dict(),
            method=self.config.method,
            curve=self.curve,
            behaviour=self.behaviour.to_dict(),
            intrinsic_by_loop=self.intrinsic_by_loop,
        )
        path = self.run.save_checkpoint(name, tensors, meta)
        self._write_curve()
        return path

    def _write_curve(self) -> None:
        if self.run is None:
            return
        record = {
            "method": self.config.method,
            "world": list(self.config.setup),
            "seed": self.config.seed,
            **self.curve,
        }
        tmp = Path(self.run.root) / (CURVE_FILE + ".tmp")
        tmp.write_text(json.dumps(record))
        tmp.replace(Path(self.run.root) / CURVE_FILE)

    # -- the program the loop runs ----------------------------------------------------------

    def epsilon(self) -> float:
        if not self.phases.current.explores:
            return self.config.separate.play_epsilon
        return self.config.rqn.epsilon.value(self.counters.episodes - self.progress.epsilon_episodes_offset)

    def test_loss(self, index: np.ndarray | None = None) -> float:
        return evaluate_loss(
            self.predictor.model, self.test_samples, self.test_index if index is None else index, self.predictor.weights
        )

    def _evaluate(self) -> None:
        self.curve["frames"].append(int(self.progress.frames))
        self.curve["test_loss"].append(self.test_loss())
        self.curve["free_flight_loss"].append(self.test_loss(self.free_index) if len(self.free_index) else float("nan"))
        self._record_measures(self.measures.of_model(self.predictor.model))
        if self.knowledge.enabled:
            for column, value in self.knowledge.score().items():
                self.curve.setdefault(column, []).append(value)
            self.curve["strategies"] = self.knowledge.strategies()
        if self.run is not None:
            self.run.log(
                self.progress.frames,
                {
                    "predictor/test_loss": self.curve["test_loss"][-1],
                    "predictor/test_loss_free_flight": self.curve["free_flight_loss"][-1],
                },
            )
        self._write_curve()
        self.observers.fire("on_eval", self, self.curve["frames"][-1], self.curve)

    def _record_measures(self, measured: dict[str, Any]) -> None:
        """Append one evaluation's contact loss and rollout errors to the curve's columns."""
        self.curve.setdefault("contact_loss", []).append(measured["contact_loss"])
        rollout = self.curve.setdefault("rollout_error_m", {})
        for horizon, error in measured["rollout_error_m"].items():
            rollout.setdefault(horizon, []).append(error)
        if self.run is not None:
            metrics = {"predictor/test_loss_contact": measured["contact_loss"]}
            metrics.update({f"predictor/rollout_error_m_{h}": e for h, e in measured["rollout_error_m"].items()})
            self.run.log(self.progress.frames, metrics)

    def _final_measures(self) -> dict[str, float | None]:
        """The last evaluation's contact loss and rollout errors, and the oracle's, as flat numbers for the unit's
        summary."""
        out: dict[str, float | None] = {}
        if self.curve.get("contact_loss"):
            out["final_contact_loss"] = self.curve["contact_loss"][-1]
        for horizon, errors in self.curve.get("rollout_error_m", {}).items():
            out[f"final_rollout_error_m_{horizon}"] = errors[-1]
        oracle = self.curve.get("oracle") or {}
        for key in ("test_loss", "contact_loss", "free_flight_loss"):
            if oracle.get(key) is not None:
                out[f"oracle_{key}"] = oracle[key]
        for horizon, error in (oracle.get("rollout_error_m") or {}).items():
            out[f"oracle_rollout_error_m_{horizon}"] = error
        return out

    def _windows(self, chunk: Chunk) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The chunk's predictor samples (inputs, targets, owner) and each world's observation before the chunk."""
        if chunk.initial_obs is not None:
            self._last_obs[chunk.stream] = chunk.initial_obs
        previous = self._last_obs[chunk.stream]
        self._last_obs[chunk.stream] = chunk.frames[-1]
        return (*action_windows(previous, chunk.frames, chunk.transition), previous)

    def process(self, chunk: Chunk) -> dict[str, float]:
        """The learner's step on one chunk: the predictor's, the reward's and the agent's part, then the phase's
        count; returns metrics for the log window."""
        phase = self.phases.current
        self._probe_before_phase()
        metrics: dict[str, float] = {}
        before, after, owner, n_frames = self._predictor_step(phase, chunk, metrics)
        if phase.intrinsic_reward:
            self._reward(phase, chunk, before, after, owner, metrics)
        metrics.update(self.settle_updates())
        if self.agent is not None and self.spec.agent_learns:
            self._agent_step(phase, chunk, metrics)
        self._advance_phase(n_frames, metrics)
        if self.spec.restarts_epsilon:
            self._maybe_restart_epsilon(metrics.get("agent/intrinsic_reward"))
        if self.overlaps and self.agent.updates_owed >= 1:
            # The updates this chunk earned run in their own thread while the loop collects the next chunk and this
            # method runs its predictor step; the replay holds what it held when they were earned (nothing is added
            # before they are settled), so they are the updates a serial learner would have run.
            self._paying = self.agent.pay_in_background()
        self.observers.fire("on_chunk", self, chunk, metrics)
        return metrics

    def _probe_before_phase(self) -> None:
        """At the first chunk of a probed agent phase, the agent's intrinsic return with the weights it starts from."""
        if self._probes_phase() and self._return_before is None:
            self.settle_updates()
            self._return_before = self._probe_return()  # the weights the phase starts from (none learnt yet)
            self.observers.fire("on_probe", self, "before", self._return_before)

    def _predictor_step(
        self, phase: Phase, chunk: Chunk, metrics: dict[str, float]
    ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray, int]:
        """The chunk's frames train the predictor where the phase says so (else they are only scored); returns each
        sample's loss before and after its update (None: no update), its world, and the frames counted."""
        inputs, targets, owner, previous = self._windows(chunk)
        n_frames = len(inputs)
        if phase.predictor_learns:
            self.knowledge.watch(chunk)
            self.identification.watch(chunk)
            measure = phase.intrinsic_reward and self.intrinsic.kind == "loss_drop"
            before, after = self.predictor.train(inputs, targets, measure=measure)
            self.progress.frames += n_frames
            metrics["predictor/train_loss"] = float(before.mean()) if n_frames else float("nan")
            self.behaviour += chunk_behaviour(previous[:, -1], chunk.frames, chunk.transition)
        else:
            before, after = self.predictor.losses(inputs, targets), None
            self.progress.agent_frames += n_frames
        return before, after, owner, n_frames

    def _reward(
        self,
        phase: Phase,
        chunk: Chunk,
        before: np.ndarray,
        after: np.ndarray | None,
        owner: np.ndarray,
        metrics: dict[str, float],
    ) -> None:
        """The chunk's rewards become the weighted extrinsic reward plus each action's intrinsic reward."""
        intrinsic = intrinsic_rewards(self.intrinsic, before, after, owner, chunk.frames, chunk.info_gain)
        extrinsic = chunk.rewards * np.float32(self.intrinsic.extrinsic_weight)
        chunk.rewards = extrinsic + intrinsic.astype(np.float32) * chunk.transition
        metrics["agent/intrinsic_reward"] = float(intrinsic[chunk.transition].mean()) if chunk.transition.any() else 0.0
        if phase.agent_learns:
            self._phase_intrinsic.add(intrinsic[chunk.transition])
        self.observers.fire("on_rewards", self, phase, chunk, intrinsic)

    def _agent_step(self, phase: Phase, chunk: Chunk, metrics: dict[str, float]) -> None:
        """The RQN's part: replay holds the transitions of agent-training phases only, each with the reward it was
        trained on: a play phase's actions carry no intrinsic reward, so they leave the agent's replay (issue 9)."""
        if not phase.agent_learns:
            self.agent.skip(chunk)
            return
        self.agent.observe(chunk)
        self.progress.agent_actions += chunk.n_transitions
        if self.overlaps:
            self.agent.owe(chunk.n_transitions)  # paid in the background, at the step's end
        else:
            metrics.update(self.agent.learn(chunk.n_transitions))

    def _advance_phase(self, n_frames: int, metrics: dict[str, float]) -> None:
        """Count the chunk's frames into the phase; at a phase's end its agent is published (and its record made)."""
        ended, loop_ended = self.phases.advance(n_frames)
        if ended is None:
            return
        record = None
        if ended.agent_learns and self.agent is not None:
            metrics.update(self.agent.pay())  # the phase's last updates, before its agent is published and probed
            self.agent.publish()  # the next phase plays with the agent just trained
            if ended.intrinsic_reward:
                record = self._close_phase_intrinsic()
        if loop_ended:
            self.progress.epsilon_episodes_offset = self.counters.episodes  # each loop explores afresh
        self.observers.fire("on_phase_end", self, ended, record)

    def settle_updates(self) -> dict[str, float]:
        """Wait for the updates running in the background, if any; their metrics (empty if none). Whatever reads the
        learner or adds to the replay settles first: the next chunk's replay write, a checkpoint, the run's end."""
        if self._paying is None:
            return {}
        paying, self._paying = self._paying, None
        return self.agent.settle(paying)

    def _close_phase_intrinsic(self) -> dict[str, float]:
        """Record the agent phase that just ended: did its intrinsic reward rise while the predictor was frozen?"""
        record = self._phase_intrinsic.record(
            len(self.intrinsic_by_loop) + 1, self.agent.updates - self._phase_updates_at_start
        )
        if self._return_before is not None:
            after, before = self._probe_return(len(self.intrinsic_by_loop)), self._return_before
            self.observers.fire("on_probe", self, "after", after)
            rise = after.intrinsic_return - before.intrinsic_return
            record.update(return_before=before.intrinsic_return, return_after=after.intrinsic_return, return_rise=rise)
            for name, probe in (("before", before), ("after", after)):
                rates = probe.behaviour.rates()
                record.update({f"{key}_{name}": rates[key] for key in PROBE_BEHAVIOUR})
            self._return_before = None
        self.intrinsic_by_loop.append(record)
        self._phase_intrinsic = PhaseIntrinsic()
        self._phase_updates_at_start = self.agent.updates
        if self.run is not None:
            self.run.log(
                self.progress.frames + self.progress.agent_frames,
                {
                    "agent/intrinsic_reward_start": record["start"],
                    "agent/intrinsic_reward_end": record["end"],
                    **{f"agent/intrinsic_{k}": record[k] for k in _RETURN_KEYS if k in record},
                },
            )
        return record

    def _probes_phase(self) -> bool:
        """Whether the current phase is an agent phase of a cycle whose intrinsic return is measured."""
        phase, length = self.phases.current, self.phases.lengths[self.phases.index]
        probe = self.config.separate.probe_actions > 0 and self.intrinsic.kind == "loss"
        return probe and phase.agent_learns and phase.intrinsic_reward and length is not None

    def _probe_return(self, loop: int | None = None) -> Probe:
        """The agent's intrinsic return on the loop's probe worlds (the same worlds before and after its phase)."""
        s = self.config.separate
        loop = len(self.intrinsic_by_loop) if loop is None else loop
        return intrinsic_return(
            self.agent.learner.network,
            self.predictor,
            self.intrinsic,
            list(self.config.setup),
            s.probe_worlds,
            s.probe_actions,
            s.play_epsilon,
            seed=self.config.seed * 1000 + loop,
        )

    def _maybe_restart_epsilon(self, intrinsic: float | None) -> None:
        r: EpsilonRestartConfig = self.config.epsilon_restart
        if r.below <= 0 or intrinsic is None:
            return
        self._low_intrinsic_chunks = self._low_intrinsic_chunks + 1 if intrinsic < r.below else 0
        if self._low_intrinsic_chunks >= r.patience_chunks and self.epsilon() < r.to:
            # Restart the schedule at `to`: shift the episode count back to where it gave `to`.
            self.progress.epsilon_episodes_offset = self.counters.episodes - self.config.rqn.epsilon.episodes_for(r.to)
            self.progress.epsilon_restarts += 1
            self._low_intrinsic_chunks = 0

    def request_stop(self, reason: str) -> None:
        """End the run after the current chunk (an observer's call: e.g. a protocol that needs one agent phase only);
        the run's reason is ``reason``."""
        self._stop_requested = reason

    def budget_reached(self) -> str | None:
        if self._stop_requested is not None:
            return self._stop_requested
        return "budget" if self.progress.frames >= self.config.frames else None

    def log_step(self) -> int:
        return self.progress.frames + self.progress.agent_frames

    def log_metrics(self, window: LogWindow) -> dict[str, float | None]:
        return {"predictor/frames": self.progress.frames}

    def finish(self) -> None:
        """The updates still owed run (so the counts are a serial learner's); the curve's last point at the budget, if
        the last evaluation fell before it."""
        if self.agent is not None:
            self.settle_updates()
            self.agent.pay()
            self.agent.close()
        if not self.curve["frames"] or (
            self.progress.frames >= self.config.frames and self.curve["frames"][-1] < self.progress.frames
        ):
            self._evaluate()

    def start(self) -> None:
        """Score the oracle once (where asked and not yet scored) and start the rollout workers; :meth:`train` does
        it first, so only a caller that steps the trainer itself needs it."""
        if self.runner is not None:
            return
        if self.config.oracle and "oracle" not in self.curve:
            self.curve["oracle"] = self.measures.oracle()
        self.loop.start_workers(self.worker_spec)

    def train(self, stop=None, progress=None) -> ActiveResult:
        """Run to the budget (or ``stop``, or an observer's :meth:`request_stop`); the run's result."""
        self.start()
        if not self.curve["frames"]:
            self._evaluate()
        reason = self.loop.train(self, stop, progress)
        return ActiveResult(
            reason=reason,
            measures={"final_test_loss": self.curve["test_loss"][-1], **self._final_measures()},
            curve=self.curve,
            counters=dataclasses.replace(self.counters),
            progress=dataclasses.replace(self.progress),
            restarts=self.runner.restarts,
            agent=self.agent_counts(),
            behaviour=self.behaviour.rates(),
            intrinsic_by_loop=self.intrinsic_by_loop,
            identification=self.identification.summary(),
        )

    def agent_counts(self) -> AgentCounts:
        """How much the RQN trained: updates, target copies, actions of agent training, and updates per such action."""
        updates, actions = self.counters.updates, self.progress.agent_actions
        return AgentCounts(
            rqn_updates=updates,
            target_copies=self.counters.target_copies,
            agent_actions=actions,
            rqn_updates_per_agent_action=updates / actions if actions else 0.0,
        )


__all__ = [
    "CHECKPOINT_KIND",
    "CURVE_FILE",
    "METHODS",
    "ActiveConfig",
    "ActiveRolloutConfig",
    "ActiveTrainer",
    "EpsilonRestartConfig",
    "OnlinePredictorConfig",
    "SeparateConfig",
    "free_flight",
    "world_test_set",
]
