"""The RQN trainer: the learner, its replay, the updates it owes, target copies and weight publishing.

Catch pre-training and the active-learning methods whose agent learns use this one class. Each
chunk of play goes into replay (:meth:`RQNTrainer.observe`); :meth:`RQNTrainer.learn` then pays
the updates the chunk's actions earned: ``replay_ratio`` sampled transitions per action, so
``n_actions * replay_ratio / batch_size`` updates, the fraction carried to the next chunk. Nothing
is learnt before ``learn_start`` transitions have been added (the one learn-start gate). Weights
are published to the parameter store every ``publish_every`` updates (and on request).

:meth:`RQNTrainer.learn` earns and pays at once. A learner with other work per chunk (active learning's
predictor step) can instead earn with :meth:`RQNTrainer.owe` and pay the next time round with
:meth:`RQNTrainer.pay_in_background`, which runs the updates in a thread of their own while that work goes on (torch
releases the GIL inside its ops), and :meth:`RQNTrainer.settle`. The updates are the same ones on the same replay
contents in the same order; only when the actors see their weights moves.
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor

import numpy as np

from physlearn.agents.config import RQNTrainingConfig
from physlearn.agents.dqn import DQNLearner, load_learner_checkpoint
from physlearn.agents.rqn import RQNInputs
from physlearn.devices import resolve_device
from physlearn.replay import FrameReplay
from physlearn.world.cursor import N_ACTIONS

#: ``publish(weights) -> version``: the parameter store's publish.
Publish = Callable[[dict], int]


class RQNTrainer:
    """Learner + replay + updates owed + publishing, configured by an :class:`RQNTrainingConfig`."""

    def __init__(
        self,
        config: RQNTrainingConfig,
        seed: int,
        publish: Publish,
        device: str,
        context: int = 0,
        actions: int = N_ACTIONS,
    ):
        """``device``: where the learner computes (the run's ``device`` key, one of
        :data:`~physlearn.devices.DEVICES`); ``context``: columns each state frame carries after its 22
        (:class:`~physlearn.agents.rqn.RQNetwork`); ``actions``: the Q-values it gives (the primitive actions, or
        an experimenter's skills)."""
        self.config = config
        device = resolve_device(device)
        self.learner = DQNLearner(config.agent, seed=seed, device=device, context=context, actions=actions)
        #: Stores the RQN's LSTM inputs, computed once an action rather than twice a sampled transition.
        self.replay = FrameReplay(config.replay_capacity, seed=seed, encoding=RQNInputs(context))
        self._publish = publish
        #: RQN updates due but not yet run, carried between chunks.
        self.updates_owed = 0.0
        self._executor: ThreadPoolExecutor | None = None

    @property
    def updates(self) -> int:
        return self.learner.updates

    @property
    def target_copies(self) -> int:
        return self.learner.target_copies

    def observe(self, chunk) -> None:
        """Add a chunk's transitions to replay."""
        self.replay.add_chunk(chunk)

    def skip(self, chunk) -> None:
        """A chunk played but not learnt from: its transitions stay out of replay, its last frames link the next."""
        self.replay.skip_chunk(chunk)

    def learn(self, n_actions: int) -> dict[str, float]:
        """Run the updates that ``n_actions`` new actions earned; mean metrics over them (empty if none ran)."""
        self.owe(n_actions)
        return self.pay()

    def owe(self, n_actions: int) -> None:
        """Count the updates that ``n_actions`` new actions earned (none before ``learn_start`` transitions)."""
        cfg = self.config
        if self.replay.transitions_added >= cfg.learn_start:
            self.updates_owed += n_actions * cfg.replay_ratio / cfg.agent.batch_size

    def pay(self) -> dict[str, float]:
        """Run every whole update owed now, publishing every ``publish_every``; mean metrics (empty if none ran)."""
        metrics, _ = self._run_owed(publish=True)
        return metrics

    def pay_in_background(self) -> Future:
        """Start paying what is owed in a thread of its own; :meth:`settle` waits for it. Nothing else may touch
        the learner or the replay meanwhile; the weights are published by :meth:`settle`, in the caller's thread."""
        if self._executor is None:
            self._executor = ThreadPoolExecutor(max_workers=1, thread_name_prefix="rqn-updates")
        return self._executor.submit(self._run_owed, False)

    def settle(self, paying: Future) -> dict[str, float]:
        """Wait for :meth:`pay_in_background`'s updates; publish once if they passed a ``publish_every`` mark."""
        metrics, publish_due = paying.result()
        if publish_due:
            self.publish()
        return metrics

    def _run_owed(self, publish: bool) -> tuple[dict[str, float], bool]:
        """(mean metrics of the updates run, whether a ``publish_every`` mark was passed and not yet published)."""
        cfg = self.config
        metrics: dict[str, list[float]] = {}
        publish_due = False
        while self.updates_owed >= 1:
            for key, value in self.learner.update_from_batch(self.replay.sample(cfg.agent.batch_size)).items():
                metrics.setdefault(key, []).append(value)
            self.updates_owed -= 1
            if self.learner.updates % cfg.publish_every == 0:
                if publish:
                    self.publish()
                else:
                    publish_due = True
        return {key: float(np.mean(values)) for key, values in metrics.items()}, publish_due

    def close(self) -> None:
        """Stop the update thread, if one was started."""
        if self._executor is not None:
            self._executor.shutdown(wait=True)
            self._executor = None

    def publish(self) -> int:
        """Publish the online network's weights now; returns the new version."""
        return self._publish(self.learner.get_weights())

    def load_agent(self, path) -> dict:
        """Start from a pre-trained agent's checkpoint (e.g. catch pre-training's); returns its metadata."""
        return load_learner_checkpoint(self.learner, path)

    def get_state(self) -> dict:
        """The learner's tensors (online and target networks, optimiser); replay is not saved."""
        return self.learner.get_state()

    def set_state(self, state: dict, updates: int, target_copies: int) -> None:
        self.learner.set_state(state)
        self.learner.updates = int(updates)
        self.learner.target_copies = int(target_copies)
