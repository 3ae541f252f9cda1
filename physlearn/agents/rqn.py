"""The recurrent Q-network (LSTM -> hidden, then Dense(hidden -> 6); see docs/agent.md) and its actor.

The state is the last 5 frames (5, 22), the frames of the last action. Before the LSTM each
column is scaled to about [-1, 1] by a fixed affine map built from the layout's named slices
(positions by the arena, velocities by the start speed limit), and each frame gets 12 *reach
features*: every puck's offset from the cursor (8) and its distance from the cursor in grab radii
(4, see :func:`reach_features`). Neither is learnt, so both are the network's input, not its weights.

The reach features are not the dissertation's (its LSTM saw the 22 raw columns). They are here
because an LSTM of 22 over raw coordinates does not learn *a puck is within grab reach*, the one
fact a curious agent needs to hold a puck (README, "An agent that learns its reward", and the
diagnosis below it): reach is |puck - cursor| < grab radius, a disc, which a linear
map of raw coordinates cannot carve out but one threshold on the distance feature can.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from physlearn.errors import InputError
from physlearn.world.constants import ARENA_HEIGHT, ARENA_WIDTH, GRAB_RADIUS, N_PUCKS, START_SPEED_LIMIT
from physlearn.world.cursor import N_ACTIONS
from physlearn.world.layout import CURSOR, FRAME_SIZE, HELD, POS, VEL, puck_view


def input_scaling() -> tuple[np.ndarray, np.ndarray]:
    """(offset, scale) of shape (22,) so that ``(frame - offset) * scale`` is about in [-1, 1]."""
    offset = np.zeros((1, FRAME_SIZE))
    scale = np.ones((1, FRAME_SIZE))
    half = np.array([ARENA_WIDTH / 2, ARENA_HEIGHT / 2])
    offset[0, CURSOR] = half
    scale[0, CURSOR] = 1 / half
    offset[0, HELD] = 0.5
    scale[0, HELD] = 2.0
    puck_view(offset)[0, :, POS] = half
    puck_view(scale)[0, :, POS] = 1 / half
    puck_view(scale)[0, :, VEL] = 1 / START_SPEED_LIMIT
    return offset[0], scale[0]


#: Distances from the cursor beyond this many grab radii all read as "far" in :func:`reach_features`.
REACH_SPAN = 4.0
#: Per frame: each puck's (dx, dy) from the cursor, then each puck's distance.
REACH_SIZE = 3 * N_PUCKS
#: Per-frame width of the LSTM's input: the scaled frame and its reach features.
RQN_INPUT_SIZE = FRAME_SIZE + REACH_SIZE


def reach_features(states: torch.Tensor) -> torch.Tensor:
    """(..., 12) from frames (..., 22): each puck's offset from the cursor and its distance in grab radii.

    Offsets are scaled by half the arena like positions (about [-2, 2]). A distance ``d`` reads as
    ``min(d / GRAB_RADIUS, REACH_SPAN) / (REACH_SPAN / 2) - 1``: -1 with the cursor on the puck's
    centre, -0.5 at the grab radius (the edge of reach), +1 from ``REACH_SPAN`` grab radii on.
    """
    half = states.new_tensor([ARENA_WIDTH / 2, ARENA_HEIGHT / 2])
    offsets = puck_view(states)[..., POS] - states[..., None, CURSOR]
    distance = torch.linalg.vector_norm(offsets, dim=-1) / GRAB_RADIUS
    closeness = distance.clamp(max=REACH_SPAN) / (REACH_SPAN / 2) - 1
    return torch.cat([(offsets / half).flatten(-2), closeness], dim=-1)


def lstm_inputs(states: torch.Tensor, offset: torch.Tensor, scale: torch.Tensor) -> torch.Tensor:
    """(..., 34 + context) from states (..., 22 + context): the frame scaled by ``(frame - offset) * scale``, its
    reach features, then the state's context columns as they are (none for the dissertation's RQN)."""
    frames = states[..., :FRAME_SIZE]
    return torch.cat([(frames - offset) * scale, reach_features(frames), states[..., FRAME_SIZE:]], dim=-1)


class RQNInputs:
    """The LSTM's per-frame inputs (..., 34 + context) from states (..., 22 + context), in numpy: the scaled frame,
    its reach features and the context columns.

    What :meth:`RQNetwork.forward` computes from a state before its LSTM, the same float32 ops on the same constants
    (the network's ``in_offset`` and ``in_scale`` buffers are :func:`input_scaling`, never trained). A replay that
    stores these (:class:`~physlearn.replay.FrameReplay` with ``encoding``) computes them once per action written,
    not twice per transition sampled (at 64 sampled transitions per action, 128 times less often).
    """

    def __init__(self, context: int = 0):
        offset, scale = input_scaling()
        self.offset = torch.tensor(offset, dtype=torch.float32)
        self.scale = torch.tensor(scale, dtype=torch.float32)
        self.context = context
        self.width = RQN_INPUT_SIZE + context

    @torch.no_grad()
    def __call__(self, frames: np.ndarray) -> np.ndarray:
        # a copy: a chunk's frames come from Ray read-only, which torch will not wrap (a chunk's copy is ~0.1 MB)
        return lstm_inputs(torch.tensor(frames, dtype=torch.float32), self.offset, self.scale).numpy()

    def frames(self, inputs: np.ndarray) -> np.ndarray:
        """The states (..., 22 + context) back from their inputs, to float32 rounding (for reading a replay)."""
        frames = inputs[..., :FRAME_SIZE] / self.scale.numpy() + self.offset.numpy()
        return np.concatenate([frames, inputs[..., RQN_INPUT_SIZE:]], axis=-1)


class RQNetwork(nn.Module):
    """Q-values (B, 6) from states (B, 5, 22): LSTM over the 5 frames, the last hidden state into a Linear.

    Called with ``encoded=True`` it takes the LSTM's inputs (B, 5, 34 + context) instead (what :class:`RQNInputs`
    makes of the states, e.g. stored so in the replay) and skips computing them.

    ``context`` > 0: each state frame carries that many more columns after its 22 (B, 5, 22 + context), passed
    to the LSTM as they are (already scaled by whoever builds them: the experimenter's question and what its
    learner knows, :mod:`physlearn.experimenter.state`); 0 is the dissertation's RQN.

    ``actions``: the Q-values it gives, one per choice: the six primitive actions (the dissertation's), or as many
    as an experimenter has skills to choose from (:mod:`physlearn.experimenter.actions`).
    """

    def __init__(self, hidden: int = 22, context: int = 0, actions: int = N_ACTIONS):
        super().__init__()
        self.hidden = hidden
        self.context = context
        self.actions = actions
        offset, scale = input_scaling()
        self.register_buffer("in_offset", torch.tensor(offset, dtype=torch.float32))
        self.register_buffer("in_scale", torch.tensor(scale, dtype=torch.float32))
        self.lstm = nn.LSTM(RQN_INPUT_SIZE + context, hidden, batch_first=True)
        self.head = nn.Linear(hidden, actions)

    def forward(self, states: torch.Tensor, encoded: bool = False) -> torch.Tensor:
        x = states if encoded else lstm_inputs(states, self.in_offset, self.in_scale)
        out, _ = self.lstm(x)
        return self.head(out[:, -1])


def shape_of(state_dict: dict) -> dict:
    """The architecture a state dict belongs to (for checking checkpoints): hidden size, per-frame input width and
    the number of Q-values (choices)."""
    return {
        "hidden": int(state_dict["head.weight"].shape[1]),
        "inputs": int(state_dict["lstm.weight_ih_l0"].shape[1]),
        "actions": int(state_dict["head.weight"].shape[0]),
    }


def check_shape(state_dict: dict, hidden: int | None, source: str, context: int = 0, actions: int = N_ACTIONS) -> None:
    """Raise :class:`~physlearn.errors.InputError` naming ``source`` unless ``state_dict`` is this RQN at ``hidden``
    (with ``context`` columns more per frame and ``actions`` Q-values).

    ``hidden=None`` accepts any hidden size.
    """
    try:
        shape = shape_of(state_dict)
    except (KeyError, IndexError, AttributeError):
        raise InputError(source, "is not an RQN network (no LSTM and head weights)") from None
    if context and shape["inputs"] != RQN_INPUT_SIZE + context:
        raise InputError(
            source, f"network takes {shape['inputs']} inputs per frame, expected {RQN_INPUT_SIZE + context}"
        )
    if not context and shape["inputs"] != RQN_INPUT_SIZE:
        raise InputError(
            source,
            f"network takes {shape['inputs']} inputs per frame, this RQN {RQN_INPUT_SIZE} ({FRAME_SIZE} columns and "
            f"{REACH_SIZE} reach features): a checkpoint from before the reach features; train the agent again",
        )
    if hidden is not None and shape["hidden"] != hidden:
        raise InputError(source, f"network has hidden size {shape['hidden']}, expected {hidden}")
    if shape["actions"] != actions:
        raise InputError(source, f"network gives {shape['actions']} Q-values, expected {actions}")


class RQNActor:
    """Epsilon-greedy over an RQN copy for a batch of worlds; weights come from a variable client.

    ``select_action`` runs one batched forward pass for all worlds; ``update`` pulls new weights
    only when the published version has moved; ``version`` is the version it acts with.
    """

    def __init__(self, hidden: int = 22, seed: int = 0, client=None, context: int = 0):
        self.network = RQNetwork(hidden, context)
        self.network.eval()
        self.rng = np.random.default_rng(seed)
        self.client = client
        self.version = -1

    @torch.no_grad()
    def greedy(self, states: np.ndarray) -> np.ndarray:
        q = self.network(torch.as_tensor(states, dtype=torch.float32))
        return q.argmax(dim=1).numpy()

    def select_action(self, states: np.ndarray, epsilon: float = 0.0) -> np.ndarray:
        """One action per world for ``states`` (M, 5, 22): random with probability ``epsilon``, else greedy."""
        actions = self.greedy(states)
        explore = self.rng.random(len(actions)) < epsilon
        if explore.any():
            actions[explore] = self.rng.integers(0, N_ACTIONS, size=int(explore.sum()))
        return actions

    def update(self, version: int | None = None, handle=None) -> bool:
        """Pull weights if ``version`` (or the client's latest) is newer than ours; True if pulled."""
        if self.client is None:
            return False
        weights, new_version = self.client.pull_if_newer(self.version, version, handle)
        if weights is None:
            return False
        self.network.load_state_dict(weights)
        self.version = new_version
        return True
