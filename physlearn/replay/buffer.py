"""A replay buffer that stores every frame once.

An agent's state is the 5 frames of its last action, so the observation that follows action
``t`` is the state before action ``t + 1``. The buffer keeps one ring of observations
``obs`` (capacity, 5, 22) float32; slot ``k`` holds the observation written ``k``-th (mod
capacity). A transition is stored in the slot of its *next* observation together with the slot
of its state (``state_slot``), its action, reward and whether it ended the episode with a
catch (``terminal``). An episode's opening observation takes a slot that is no transition
(``transition`` false, the chunk's name for the same mask). States are thus indices, and a sampled batch
gathers them; nothing is stored twice. A transition whose state slot has since been overwritten (its ``state_stamp``
no longer matches the slot's ``stamp``) is never sampled.

With an ``encoding`` (the RQN trainer's: :class:`~physlearn.agents.rqn.RQNInputs`) the ring holds, instead of the
raw frames, what the learner's network computes from them before its LSTM (34 columns a frame), computed once as each
action is written rather than on every sampled state and next state; a batch then says ``encoded``.

Memory: 5 x 22 x 4 = 440 bytes per action plus 22 bytes of bookkeeping, so a million actions
take about 0.46 GB (:attr:`nbytes`); encoded, 5 x 34 x 4 = 680 bytes, about 0.70 GB.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np

from physlearn.world.constants import FRAMES_PER_ACTION
from physlearn.world.layout import FRAME_SIZE

if TYPE_CHECKING:  # the chunk's module imports the agents, which import this one
    from physlearn.distributed.workers import Chunk


class Encoding(Protocol):
    """What a replay stores of each observation: ``(..., 5, 22) -> (..., 5, width)`` float32."""

    width: int

    def __call__(self, frames: np.ndarray) -> np.ndarray: ...


@dataclass(frozen=True)
class ReplayBatch:
    """A minibatch of B transitions, what the learner trains on."""

    states: np.ndarray  #: (B, 5, 22) float32, the frames of the action before (encoded: (B, 5, width))
    actions: np.ndarray  #: (B,) int64
    rewards: np.ndarray  #: (B,) float32
    next_states: np.ndarray  #: (B, 5, 22) float32, the frames of the action (encoded: (B, 5, width))
    terminals: np.ndarray  #: (B,) float32, 1 where the action ended its episode with a catch (no bootstrap)
    #: True where the states are the replay's encoding of the frames (the network's inputs), not the frames
    encoded: bool = False

    def __len__(self) -> int:
        return len(self.actions)


class FrameReplay:
    """The ring of observations and the transitions between them (the module's docstring has the layout).

    Without an ``encoding`` it holds the raw 22-column frames; with one, the encoding's ``width`` columns (the RQN
    trainer's :class:`~physlearn.agents.rqn.RQNInputs`, whose context columns carry the experimenter's).
    """

    def __init__(self, capacity: int, seed: int = 0, encoding: Encoding | None = None):
        if capacity < 2:
            raise ValueError("capacity must be at least 2")
        self.capacity = int(capacity)
        #: How observations are stored (None: the raw frames); observations come in as frames either way.
        self.encoding = encoding
        width = FRAME_SIZE if encoding is None else encoding.width
        self.obs = np.zeros((self.capacity, FRAMES_PER_ACTION, width), dtype=np.float32)
        self.stamp = np.full(self.capacity, -1, dtype=np.int64)  # write counter of the slot's content
        self.state_slot = np.zeros(self.capacity, dtype=np.int32)
        self.state_stamp = np.full(self.capacity, -2, dtype=np.int64)
        self.actions = np.zeros(self.capacity, dtype=np.int8)
        self.rewards = np.zeros(self.capacity, dtype=np.float32)
        self.terminal = np.zeros(self.capacity, dtype=bool)
        self.transition = np.zeros(self.capacity, dtype=bool)
        self.writes = 0
        self.transitions_added = 0
        #: stream id -> (slots (M,), stamps (M,)) of each world's latest observation
        self._last: dict[object, tuple[np.ndarray, np.ndarray]] = {}
        #: stream id -> each world's observation (M, 5, 22) after chunks that were skipped, written only when the
        #: stream's next chunk is added (so skipped play costs no slots)
        self._skipped: dict[object, np.ndarray] = {}
        self.rng = np.random.default_rng(seed)

    @property
    def nbytes(self) -> int:
        arrays = (
            self.obs,
            self.stamp,
            self.state_slot,
            self.state_stamp,
            self.actions,
            self.rewards,
            self.terminal,
            self.transition,
        )
        return int(sum(a.nbytes for a in arrays))

    def __len__(self) -> int:
        """Transitions that can be sampled now."""
        return int(self._sampleable().sum())

    def _sampleable(self) -> np.ndarray:
        return self.transition & (self.stamp[self.state_slot] == self.state_stamp)

    def _encode(self, frames: np.ndarray) -> np.ndarray:
        return frames if self.encoding is None else self.encoding(frames)

    def _write(self, observations: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Store ``observations`` (already encoded) in the next slots."""
        n = len(observations)
        stamps = self.writes + np.arange(n)
        slots = stamps % self.capacity
        self.obs[slots] = observations
        self.stamp[slots] = stamps
        self.transition[slots] = False
        self.writes += n
        return slots, stamps

    def start_streams(self, stream, observations: np.ndarray) -> None:
        """The first observations (M, 5, 22) of the M worlds of ``stream`` (e.g. one worker's worlds)."""
        self._last[stream] = self._write(self._encode(observations))

    def add(
        self,
        stream,
        actions: np.ndarray,
        rewards: np.ndarray,
        next_obs: np.ndarray,
        terminal: np.ndarray,
        transition: np.ndarray | None = None,
    ) -> None:
        """One action of every world of ``stream``: (M,) arrays and ``next_obs`` (M, 5, 22).

        Where ``transition`` is false the world ran its opening action after a restart: its
        frames become the world's first observation and no transition is stored.
        """
        self._add_encoded(stream, actions, rewards, self._encode(next_obs), terminal, transition)

    def _add_encoded(self, stream, actions, rewards, next_obs, terminal, transition) -> None:
        prev_slots, prev_stamps = self._last[stream]
        slots, stamps = self._write(next_obs)
        self.state_slot[slots] = prev_slots
        self.state_stamp[slots] = prev_stamps
        self.actions[slots] = actions
        self.rewards[slots] = rewards
        self.terminal[slots] = terminal
        self.transition[slots] = True if transition is None else transition
        self.transitions_added += len(slots) if transition is None else int(transition.sum())
        self._last[stream] = (slots, stamps)

    def add_chunk(self, chunk: Chunk) -> None:
        """A worker's chunk (:class:`~physlearn.distributed.workers.Chunk`), on the stream of its worker's life.

        Its frames are encoded in one call (one per action would pay the encoding's fixed cost per action)."""
        if chunk.initial_obs is not None:
            self.start_streams(chunk.stream, chunk.initial_obs)
        if chunk.stream in self._skipped:
            self.start_streams(chunk.stream, self._skipped.pop(chunk.stream))
        frames = self._encode(chunk.frames)
        for t in range(chunk.n_steps):
            self._add_encoded(
                chunk.stream,
                chunk.actions[t],
                chunk.rewards[t],
                frames[t],
                chunk.terminal[t],
                chunk.transition[t],
            )

    def skip_chunk(self, chunk: Chunk) -> None:
        """A chunk whose transitions stay out of replay; the stream's next chunk starts from its last observations."""
        self._skipped[chunk.stream] = chunk.frames[-1].copy()

    def sample(self, batch_size: int) -> ReplayBatch:
        """A uniform minibatch of sampleable transitions (with replacement; rejection sampling)."""
        filled = min(self.writes, self.capacity)
        chosen: list[np.ndarray] = []
        have = 0
        for _ in range(100):
            draw = self.rng.integers(0, filled, size=2 * batch_size) if filled else np.zeros(0, dtype=np.int64)
            ok = draw[self.transition[draw] & (self.stamp[self.state_slot[draw]] == self.state_stamp[draw])]
            chosen.append(ok)
            have += len(ok)
            if have >= batch_size:
                break
        if have == 0:
            raise ValueError("replay holds no transitions")
        idx = np.concatenate(chosen)[:batch_size]
        if len(idx) < batch_size:
            idx = idx[self.rng.integers(0, len(idx), size=batch_size)]
        return ReplayBatch(
            states=self.obs[self.state_slot[idx]],
            actions=self.actions[idx].astype(np.int64),
            rewards=self.rewards[idx],
            next_states=self.obs[idx],
            terminals=self.terminal[idx].astype(np.float32),
            encoded=self.encoding is not None,
        )
