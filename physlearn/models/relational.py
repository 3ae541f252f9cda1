"""The relational world predictor: a one-step interaction network over the four pucks.

Why this form. The pucks world is a few bodies under pairwise laws (forces ``G_ij M_i M_j / r^2``,
elastic contacts whose outcome depends on the two masses) plus per-body effects (walls, damping,
the drag of a held puck towards the cursor). An interaction network (Battaglia et al. 2016) is
that structure written as a network: an edge function applied to every ordered pair of pucks
computes the effect of the sender on the receiver from their relation, the effects are summed,
and a node function maps each puck's own state and the summed effects to its change. The same
edge function serves all twelve ordered pairs and the same node function all four pucks, so each
collision or force seen in training teaches every pair and puck; the LSTM on the raw 22 numbers
has to learn each puck's walls and each pair's contacts separately. We take the one-step form of
graph network simulators (Sanchez-Gonzalez et al. 2020): encode, one round of message passing
(all interactions here are between two bodies, so one round suffices), decode a per-puck change,
integrate it semi-implicitly (``v' = v + dv``, ``x' = x + dt v' + dx``), with inputs and outputs
normalised by statistics of the training set (:meth:`RelationalPredictor.fit_normalisation`).
Like the Additive LSTM it predicts the change from the last input frame.

Inputs, all from the 5 input frames (B, 5, 22):

* per puck (node): its last velocity; its history as differences (velocity changes between
  consecutive frames and position changes beyond ``dt v``, which show recent contacts, drags and
  spin); its distances to the four wall faces now and after one free step, clipped at
  ``WALL_REACH`` (the walls as per-puck features); its held flags; the cursor relative to it, that
  offset times the held flag (the drag impulse is proportional to it) and the cursor's velocity;
  and a one-hot puck index;
* per ordered pair (edge): relative position, distance, unit vector, ``1/r^2`` and ``d/r^3``
  (the direction and size of an inverse-square force), relative velocity and approach rate, the
  gap between the rims now and after one free step (clipped at ``CONTACT_REACH``), and a one-hot
  pair index (AB, AC, ..., CD).

The hidden properties of a world are represented explicitly, so that continued training on one
world (the dissertation's way of adapting to it) can learn them: the one-hot puck and pair
indices; one learned coefficient per ordered pair multiplying ``d/r^3`` in the velocity change
(an inverse-square force ``k_ij d/r^3`` is then exact, with ``k_ij = dt G_ij M_j``); and one
learned gain per ordered pair on the edge function's effect (a collision's impulse scales with the
mass ratio, so a heavier sender gives a larger effect). Pre-trained on random worlds these average
out (near zero and one); in one world they are free to take that world's values.

The free-motion rule (``RelationalConfig.free_motion``, ``none`` by default). Away from walls and other pucks,
and not held, a puck obeys the world's step exactly: ``v' = (v + a)(1 - dt c)``, ``x' = x + dt v'``, with
``a`` the pair forces' velocity change, which moves little in one frame. So there the model carries the
last step's ``a`` on (read back from the last two frames, corrected by the learned pair forces' change)
instead of asking the network. The network is trained for collisions, whose changes are metres per second,
and its output in free flight carried noise of a few cm/s: a tenth of a millimetre per frame, more than
constant velocity's own error there, and too little of the loss for training to remove. Where a contact,
the wall's skin or the cursor's pull may act (:func:`contact_gate`), the network predicts as before.
With ``predict`` the network trains as it would without the rule (on every window: torch's train mode) and
the rule takes the free pucks when the model predicts (eval mode: evaluation, rollouts, test losses); with
``always`` the rule is in place in training too, so the network learns only near contacts, which it then
does worse (README, "The free-motion rule").

The setup-conditioned form (``RelationalConfig.conditioned``, off by default; docs/conditioned.md). The model reads a
world latent z (:mod:`physlearn.models.world_latent`: a force coefficient per pair and a log2-mass per puck) in three
places: the inverse-square term's coefficient of each ordered pair is the world's own ``dt 3 s_ij M_j`` from z (plus
the learned ``pair_force``); each edge's input carries the pair's ``s`` and the receiver's and sender's log2-mass
(collisions depend on the mass ratio); each node's input carries its own log2-mass (the drag of a held puck divides
by it). z is passed to :meth:`RelationalPredictor.forward`, or else taken from the model's current world
(:meth:`RelationalPredictor.set_world`, the prior mean until set), so every caller that knows nothing of z predicts
as for an unknown world. z enters unnormalised: its entries are already of order one. An unconditioned model (every
checkpoint from before) has none of this and ignores z.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import TYPE_CHECKING

import torch
from torch import nn

from physlearn.config import option
from physlearn.models.world_latent import FORCES, LATENT_SIZE, MASSES, pair_coefficients, prior_mean
from physlearn.world.constants import (
    CENTRE_X_MAX,
    CENTRE_X_MIN,
    CENTRE_Y_MAX,
    CENTRE_Y_MIN,
    DT,
    FREE_DAMPING,
    HELD_DAMPING,
    N_PUCKS,
    PUCK_RADIUS,
)
from physlearn.world.layout import CURSOR, HELD, POS, PUCK_FIELDS, VEL, puck_view
from physlearn.world.setups import PAIRS

if TYPE_CHECKING:
    from physlearn.models.config import ModelConfig

#: Centre distances (m) are taken as at least this in the inverse-square terms: overlapping centres (only in
#: made-up inputs; the world keeps pucks 0.5 m apart) give a large force, not an infinite one.
MIN_DISTANCE = 1e-3
#: Wall distances beyond this (m) are clipped: a far wall has no effect on the next frame.
WALL_REACH = 0.5
#: Rim gaps beyond this (m) are clipped: pucks that far apart cannot touch within a frame.
CONTACT_REACH = 0.5
#: The free-motion gate (``RelationalConfig.free_motion``): a puck whose nearest wall or rim was at least
#: ``FREE_FROM`` away at each of the last step's and the next step's ends (and their free-step ends) is in free
#: motion; one within ``CONTACT_FROM`` may be in contact, and the network predicts it; between, a linear blend.
#: Measured on Table 6.1's test set (README, "The free-motion gate"): beyond 0.01 m the free-motion rule's
#: velocity is within 36 mm/s of the truth in every one of 200,000 windows, nearer it is off by metres per
#: second where contacts begin (a wall's 0.01 m skin, the 0.005 m slop between pucks).
CONTACT_FROM = 0.01
FREE_FROM = 0.02
#: ``RelationalConfig.free_motion``: never, when predicting (eval mode) only, or always (training too).
FREE_MOTION = ("none", "predict", "always")
#: A free puck's velocity is multiplied by this each step (DESIGN: ``v *= 1 - dt c``).
FREE_DAMPING_FACTOR = 1.0 - DT * FREE_DAMPING
#: A puck held now or at any time before (the reference never resets it: docs/world.md) is damped by this instead.
HELD_DAMPING_FACTOR = 1.0 - DT * HELD_DAMPING
#: Ordered pairs (receiver, sender), grouped by receiver so the sum over senders is a reshape.
EDGES: tuple[tuple[int, int], ...] = tuple((i, j) for i in range(N_PUCKS) for j in range(N_PUCKS) if i != j)
SENDERS_PER_PUCK = N_PUCKS - 1
#: Gathers as matrices (12, 4), so that a gather and its gradient are one batched matmul each.
SENDER_MATRIX = torch.zeros(len(EDGES), N_PUCKS)
SENDER_MATRIX[range(len(EDGES)), [j for _, j in EDGES]] = 1.0
RECEIVER_MATRIX = torch.zeros(len(EDGES), N_PUCKS)
RECEIVER_MATRIX[range(len(EDGES)), [i for i, _ in EDGES]] = 1.0
DIFFERENCE_MATRIX = SENDER_MATRIX - RECEIVER_MATRIX
#: Gathers per-puck [receiver part, sender part] rows (puck p's at 2p, 2p + 1) to their sum per ordered pair (12, 8).
ENDPOINT_MATRIX = torch.stack([RECEIVER_MATRIX, SENDER_MATRIX], dim=-1).reshape(len(EDGES), 2 * N_PUCKS)
#: For each ordered pair, the index of its unordered pair in the world setup's order (AB, AC, ..., CD).
PAIR_OF_EDGE = torch.tensor([PAIRS.index((min(i, j), max(i, j))) for i, j in EDGES])
N_HISTORY = 4  # differences between the 5 input frames
NODE_FEATURES = 2 + 2 * N_HISTORY + 2 * N_HISTORY + 4 + 4 + (N_HISTORY + 1) + 2 + 2 + 2 + N_PUCKS
EDGE_FEATURES = 2 + 1 + 2 + 1 + 2 + 2 + 1 + 1 + 1 + len(PAIRS)
#: The decoded change per puck: position beyond ``dt v'`` (2), velocity change (2).
CHANGE_SIZE = len(PUCK_FIELDS)
#: What a conditioned model adds from z: per node its log2-mass; per edge the pair's force coefficient and the
#: receiver's and sender's log2-masses.
NODE_LATENT_FEATURES = 1
EDGE_LATENT_FEATURES = 3
assert len(EDGES) == len(list(itertools.permutations(range(N_PUCKS), 2)))


@dataclass
class RelationalConfig:
    """The relational predictor's size and its free-motion rule (used when ``kind`` is relational)."""

    width: int = option(
        64, "width of the node encoder, edge function and node function (two hidden layers each)", min=1, max=4096
    )
    free_motion: str = option(
        "none",
        "where a puck far from walls and other pucks and not held moves by the free-motion rule (damped velocity "
        "plus the last step's force, carried on by the learned pair forces) instead of the network's output: "
        "none; predict (only when predicting, model.eval(): the network trains alone on every window); always "
        "(in training too: the network then learns only near contacts)",
        choices=FREE_MOTION,
    )
    conditioned: bool = option(
        False,
        "read a world latent z (a force coefficient per pair, a log2-mass per puck; docs/conditioned.md): its "
        "pair forces become the inverse-square term and it is an input of every node and edge",
    )


def _mlp(n_in: int, width: int, n_out: int) -> nn.Sequential:
    return nn.Sequential(nn.Linear(n_in, width), nn.ReLU(), nn.Linear(width, width), nn.ReLU(), nn.Linear(width, n_out))


def _wall_distances(pos: torch.Tensor) -> torch.Tensor:
    """Distances (..., 4) of puck centres to where they touch the four walls, clipped at ``WALL_REACH``."""
    x, y = pos[..., 0], pos[..., 1]
    distances = torch.stack([x - CENTRE_X_MIN, CENTRE_X_MAX - x, y - CENTRE_Y_MIN, CENTRE_Y_MAX - y], dim=-1)
    return distances.clamp(max=WALL_REACH)


def node_features(frames: torch.Tensor) -> torch.Tensor:
    """Per-puck inputs (B, 4, NODE_FEATURES) from frames (B, 5, 22)."""
    batch = frames.shape[0]
    pucks = puck_view(frames)  # (B, 5, 4, 4)
    pos, vel = pucks[..., POS], pucks[..., VEL]
    last_pos, last_vel = pos[:, -1], vel[:, -1]
    dvel = vel[:, 1:] - vel[:, :-1]  # (B, 4 steps, 4 pucks, 2)
    dpos = pos[:, 1:] - pos[:, :-1] - DT * vel[:, 1:]  # position change beyond dt v'
    held = frames[..., HELD].transpose(1, 2)  # (B, 4 pucks, 5 frames)
    cursor = frames[:, -1, None, CURSOR]  # (B, 1, 2)
    to_cursor = cursor - last_pos
    cursor_vel = (frames[:, -1, CURSOR] - frames[:, -2, CURSOR]) / DT
    parts = [
        last_vel,
        dvel.permute(0, 2, 1, 3).reshape(batch, N_PUCKS, -1),
        dpos.permute(0, 2, 1, 3).reshape(batch, N_PUCKS, -1),
        _wall_distances(last_pos),
        _wall_distances(last_pos + DT * last_vel),
        held,
        to_cursor,
        to_cursor * held[..., -1:],
        cursor_vel[:, None].expand(-1, N_PUCKS, -1),
        torch.eye(N_PUCKS, dtype=frames.dtype, device=frames.device).expand(batch, -1, -1),
    ]
    return torch.cat(parts, dim=-1)


def to_edges(per_puck: torch.Tensor, matrix: torch.Tensor) -> torch.Tensor:
    """Per-puck values (B, 4, F) to per-ordered-pair ones (B, 12, F) by a gather ``matrix`` (12, 4)."""
    return torch.matmul(matrix.to(per_puck.dtype), per_puck)


def pair_geometry(last_pos: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Relative positions sender - receiver (B, 12, 2) and distances (B, 12, 1) of the ordered pairs."""
    rel = to_edges(last_pos, DIFFERENCE_MATRIX)
    return rel, rel.norm(dim=-1, keepdim=True).clamp(min=MIN_DISTANCE)


def edge_features(frames: torch.Tensor, geometry: tuple[torch.Tensor, torch.Tensor] | None = None) -> torch.Tensor:
    """Per-ordered-pair inputs (B, 12, EDGE_FEATURES) from frames (B, 5, 22).

    ``geometry``: the last frame's :func:`pair_geometry`, where the caller has it already.
    """
    batch = frames.shape[0]
    last = puck_view(frames[:, -1])  # (B, 4, 4)
    rel, dist = geometry if geometry is not None else pair_geometry(last[..., POS])
    rel_vel = to_edges(last[..., VEL], DIFFERENCE_MATRIX)
    unit = rel / dist
    inverse_square = dist.pow(-2)
    after_step = (rel + DT * rel_vel).norm(dim=-1, keepdim=True)
    pair = torch.eye(len(PAIRS), dtype=frames.dtype, device=frames.device)[PAIR_OF_EDGE].expand(batch, -1, -1)
    parts = [
        rel,
        dist,
        unit,
        inverse_square,
        unit * inverse_square,
        rel_vel,
        (rel_vel * unit).sum(dim=-1, keepdim=True),
        (dist - 2 * PUCK_RADIUS).clamp(max=CONTACT_REACH),
        (after_step - 2 * PUCK_RADIUS).clamp(max=CONTACT_REACH),
        pair,
    ]
    return torch.cat(parts, dim=-1)


def nearest_surface(pos: torch.Tensor) -> torch.Tensor:
    """Per puck (B, 4): the smaller of its nearest wall distance and its nearest rim gap, at positions (B, 4, 2)."""
    walls = _wall_distances(pos).amin(dim=-1)
    _, dist = pair_geometry(pos)
    rims = (dist[..., 0] - 2 * PUCK_RADIUS).reshape(len(pos), N_PUCKS, SENDERS_PER_PUCK).amin(dim=-1)
    return torch.minimum(walls, rims)


def nearest_surface_over_steps(frames: torch.Tensor) -> torch.Tensor:
    """Per puck (B, 4): its nearest wall or rim over the last step and the next, from frames (B, 5, 22).

    The free-motion rule carries the last step's force on, so that step must have been free too: the
    distances are taken at the last two frames and after a free step from each (a fast puck can bounce
    off a wall within the step).
    """
    pucks = puck_view(frames[:, -2:])  # (B, 2, 4, 4)
    pos, vel = pucks[..., POS], pucks[..., VEL]
    instants = torch.cat([pos, pos + DT * vel], dim=1)  # (B, 4 instants, 4 pucks, 2)
    return nearest_surface(instants.reshape(-1, N_PUCKS, 2)).reshape(len(frames), -1, N_PUCKS).amin(dim=1)


def surface_gate(frames: torch.Tensor) -> torch.Tensor:
    """Per puck (B, 4): 1 where it may touch a wall or a puck over the last step or the next
    (:func:`nearest_surface_over_steps`), 0 where it cannot, blended between; held or not."""
    nearest = nearest_surface_over_steps(frames)
    return ((FREE_FROM - nearest) / (FREE_FROM - CONTACT_FROM)).clamp(0.0, 1.0)


def held_gate(frames: torch.Tensor) -> torch.Tensor:
    """Per puck (B, 4): 1 where it is held in any of the 5 frames, else 0."""
    return frames[..., HELD].amax(dim=1)


def contact_gate(frames: torch.Tensor) -> torch.Tensor:
    """Per puck (B, 4, 1): 1 where it may touch a wall or a puck or is held, 0 in free motion, blended between.

    A puck near a surface (:func:`surface_gate`), or held in any of the 5 frames (:func:`held_gate`), is not free.
    """
    return torch.maximum(surface_gate(frames), held_gate(frames))[..., None]


def free_step_velocity(
    frames: torch.Tensor, force_now: torch.Tensor | float = 0.0, force_before: torch.Tensor | float = 0.0
) -> torch.Tensor:
    """Each puck's next velocity (B, 4, 2) by the world's free step ``v' = (v + a)(1 - dt c)``.

    ``a`` is the last step's force (its velocity change, read back from the last two frames) moved on by
    what a force model expects of it now, ``force_now``, against what it expected then, ``force_before``.
    """
    previous_vel = puck_view(frames[:, -2])[..., VEL]
    vel = puck_view(frames[:, -1])[..., VEL]
    force = vel / FREE_DAMPING_FACTOR - previous_vel + force_now - force_before
    return (vel + force) * FREE_DAMPING_FACTOR


def inverse_square_change(rel: torch.Tensor, dist: torch.Tensor, coefficients: torch.Tensor) -> torch.Tensor:
    """The pair forces' velocity change (B, 4, 2) over one step: sum over senders of ``k_ij d/r^3``, from
    :func:`pair_geometry`'s ``rel`` and ``dist`` and the coefficients (B, 12) or (12,) of
    :func:`~physlearn.models.world_latent.pair_coefficients`."""
    per_edge = coefficients[..., None] * rel * dist.pow(-3)
    return per_edge.reshape(len(rel), N_PUCKS, SENDERS_PER_PUCK, 2).sum(dim=2)


def damping_factors(damped: torch.Tensor | None, dtype: torch.dtype) -> torch.Tensor | float:
    """Each puck's velocity factor over one step, (..., 4, 1): the held damping's for the ``damped`` (..., 4) bool
    (held now or before), the free one's for the rest; None: every puck's is the free one."""
    if damped is None:
        return FREE_DAMPING_FACTOR
    return torch.where(damped, HELD_DAMPING_FACTOR, FREE_DAMPING_FACTOR).to(dtype)[..., None]


def _std(values: torch.Tensor) -> torch.Tensor:
    """Standard deviation per column; a constant column gets 1 (it carries no scale)."""
    std = values.std(dim=0)
    return torch.where(std > 1e-6, std, torch.ones_like(std))


class RelationalPredictor(nn.Module):
    """Next frame's 16 puck values from the last 5 frames (B, 5, 22), by one round of message passing."""

    def __init__(self, config: ModelConfig):
        super().__init__()
        self.config = config
        width = config.relational.width
        self.conditioned = config.relational.conditioned
        node_in = NODE_FEATURES + (NODE_LATENT_FEATURES if self.conditioned else 0)
        edge_in = EDGE_FEATURES + (EDGE_LATENT_FEATURES if self.conditioned else 0)
        self.node_encoder = _mlp(node_in, width, width)
        # The edge function's first layer acts on [receiver latent, sender latent, edge features];
        # it is split so the latent parts are computed once per puck rather than once per pair.
        self.edge_receiver = nn.Linear(width, width, bias=False)
        self.edge_sender = nn.Linear(width, width, bias=False)
        self.edge_input = nn.Linear(edge_in, width)
        self.edge_function = nn.Sequential(nn.ReLU(), nn.Linear(width, width), nn.ReLU(), nn.Linear(width, width))
        self.node_function = _mlp(2 * width, width, CHANGE_SIZE)
        #: Per ordered pair: the coefficient of the inverse-square term ``d/r^3`` in the velocity change.
        self.pair_force = nn.Parameter(torch.zeros(len(EDGES)))
        #: Per ordered pair: the gain (1 + this) on the edge function's effect.
        self.pair_gain = nn.Parameter(torch.zeros(len(EDGES)))
        self.register_buffer("node_mean", torch.zeros(NODE_FEATURES))
        self.register_buffer("node_std", torch.ones(NODE_FEATURES))
        self.register_buffer("edge_mean", torch.zeros(EDGE_FEATURES))
        self.register_buffer("edge_std", torch.ones(EDGE_FEATURES))
        self.register_buffer("change_mean", torch.zeros(CHANGE_SIZE))
        self.register_buffer("change_std", torch.ones(CHANGE_SIZE))
        #: The world z used where forward() is given none (conditioned models): not saved with the weights.
        self.register_buffer("world", torch.from_numpy(prior_mean()), persistent=False)
        if config.zero_init_output:
            nn.init.zeros_(self.node_function[-1].weight)
            nn.init.zeros_(self.node_function[-1].bias)

    def set_world(self, z: torch.Tensor | None) -> None:
        """Make ``z`` (10,) the world forward() uses when given none; None: back to the prior mean."""
        value = torch.from_numpy(prior_mean()) if z is None else torch.as_tensor(z, dtype=torch.float32).detach()
        if value.shape != (LATENT_SIZE,):
            raise ValueError(f"a world latent has {LATENT_SIZE} numbers, got shape {tuple(value.shape)}")
        self.world.copy_(value)

    def _latent(self, z: torch.Tensor | None, batch: int) -> torch.Tensor | None:
        """z as (B, 10) for a conditioned model (the model's world where None), None for an unconditioned one."""
        if not self.conditioned:
            return None
        z = self.world if z is None else z.to(self.world.dtype)
        if z.shape[-1] != LATENT_SIZE or z.dim() not in (1, 2):
            raise ValueError(f"z must be ({LATENT_SIZE},) or (B, {LATENT_SIZE}), got shape {tuple(z.shape)}")
        return z.expand(batch, -1) if z.dim() == 1 else z

    def _coefficients(self, z: torch.Tensor | None) -> torch.Tensor:
        """Each ordered pair's inverse-square coefficient, (12,) or (B, 12): learned, plus z's pair forces."""
        if z is None:
            return self.pair_force
        return self.pair_force + pair_coefficients(z, EDGES, PAIR_OF_EDGE)

    @staticmethod
    def _latent_features(z: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """z's node inputs (B, 4, 1), each puck's log2-mass, and edge inputs (B, 12, 3): s_ij, m_i, m_j."""
        masses = z[:, MASSES]
        receivers = torch.tensor([i for i, _ in EDGES], device=z.device)
        senders = torch.tensor([j for _, j in EDGES], device=z.device)
        strengths = z[:, FORCES][:, PAIR_OF_EDGE.to(z.device)]
        edges = torch.stack([strengths, masses[:, receivers], masses[:, senders]], dim=-1)
        return masses[..., None], edges

    def _decoded_change(
        self, frames: torch.Tensor, geometry: tuple[torch.Tensor, torch.Tensor], z: torch.Tensor | None = None
    ) -> torch.Tensor:
        """The node function's change per puck (B, 4, 4) in normalised units.

        The edge function is ``phi(e_ij) = L3(relu(L2(relu(L1([n_i, n_j, f_ij])))))`` on every ordered pair, its
        effects weighted by the pair gains ``g_ij`` and summed per receiver. It is computed in a cheaper but
        equal form (``tests/models/test_relational.py`` checks it against the literal one): ``L1``'s latent parts
        are applied once per puck, not once per pair, and gathered to the pairs by one batched matmul that also
        adds the edge features' part; and since ``L3`` is affine, ``sum_j g_ij L3(h_ij) = L3'(sum_j g_ij h_ij)``
        (``L3`` with its bias times ``sum_j g_ij``), so ``L3`` runs on 4 receivers instead of 12 pairs, and the
        gain-weighted sum is one matmul by a (4, 12) matrix.
        """
        batch, width = len(frames), self.config.relational.width
        nodes = (node_features(frames) - self.node_mean) / self.node_std
        edges = (edge_features(frames, geometry) - self.edge_mean) / self.edge_std
        if z is not None:
            node_latent, edge_latent = self._latent_features(z)
            nodes = torch.cat([nodes, node_latent.to(nodes.dtype)], dim=-1)
            edges = torch.cat([edges, edge_latent.to(edges.dtype)], dim=-1)
        nodes = self.node_encoder(nodes)
        # Per puck its receiver and sender parts, as rows 2p and 2p + 1 of (B, 8, width).
        latents = torch.cat([self.edge_receiver.weight, self.edge_sender.weight])
        endpoints = nn.functional.linear(nodes, latents).view(batch, 2 * N_PUCKS, width)
        hidden = torch.baddbmm(
            self.edge_input(edges), ENDPOINT_MATRIX.to(nodes.dtype).expand(batch, -1, -1), endpoints
        )  # (B, 12, width)
        *hidden_layers, last = self.edge_function
        for layer in hidden_layers:
            hidden = layer(hidden)
        gains = RECEIVER_MATRIX.T.to(hidden.dtype) * (1.0 + self.pair_gain)  # (4, 12): g_ij at (i, edge ij)
        summed = torch.matmul(gains, hidden)  # (B, 4, width)
        effects = nn.functional.linear(summed, last.weight) + gains.sum(dim=1, keepdim=True) * last.bias
        return self.node_function(torch.cat([nodes, effects], dim=-1))

    @property
    def uses_free_motion(self) -> bool:
        """Whether the free-motion rule takes the free pucks now: always, or with ``predict`` in eval mode."""
        mode = self.config.relational.free_motion
        return mode == "always" or (mode == "predict" and not self.training)

    def _free_motion(
        self, frames: torch.Tensor, geometry: tuple[torch.Tensor, torch.Tensor], coefficients: torch.Tensor
    ) -> torch.Tensor:
        """Each puck's next velocity (B, 4, 2) if it moves freely: the world's step ``v' = (v + a) (1 - dt c)``.

        ``a``, the force's velocity change, is the last step's (read back from it) carried on by the learned
        pair forces: ``a = a_last + K(x) - K(x_last)``, ``K`` the sum of ``k_ij d/r^3``. With ``K`` unlearned
        (pre-trained on random worlds) that repeats the last step's force; with ``K`` the world's own it
        follows the force as the distances change.
        """
        previous_pos = puck_view(frames[:, -2])[..., POS]
        before = inverse_square_change(*pair_geometry(previous_pos), coefficients)
        return free_step_velocity(frames, inverse_square_change(*geometry, coefficients), before)

    def free_step(self, frames: torch.Tensor, z: torch.Tensor, damped: torch.Tensor | None = None) -> torch.Tensor:
        """Next pucks (B, 16) by the world's free step with z's pair forces, ``v' = (v + K_z(x))(1 - dt c)``,
        ``x' = x + dt v'``: exact for pucks in free motion under the true z (no network). World inference scores
        z on free-motion windows with it (:mod:`physlearn.inference.gradient`). ``damped`` (B, 4) bool: the pucks
        held at or before the last input frame, which keep the held damping ``c``
        (:func:`physlearn.world.layout.held_so_far`); None: none was."""
        last = puck_view(frames[:, -1])
        coefficients = pair_coefficients(self._latent(z, len(frames)), EDGES, PAIR_OF_EDGE)
        force = inverse_square_change(*pair_geometry(last[..., POS]), coefficients)
        vel = (last[..., VEL] + force) * damping_factors(damped, last.dtype)
        pos = last[..., POS] + DT * vel
        return torch.cat([pos, vel], dim=-1).reshape(len(frames), -1)

    def forward(self, frames: torch.Tensor, z: torch.Tensor | None = None) -> torch.Tensor:
        """Next pucks (B, 16) from frames (B, 5, 22); ``z`` (10,) or (B, 10) the world (conditioned models only)."""
        last = puck_view(frames[:, -1])
        geometry = pair_geometry(last[..., POS])
        z = self._latent(z, len(frames))
        coefficients = self._coefficients(z)
        change = self._decoded_change(frames, geometry, z) * self.change_std + self.change_mean
        vel = last[..., VEL] + change[..., VEL] + inverse_square_change(*geometry, coefficients)
        dpos = change[..., POS]
        if self.uses_free_motion:
            gate = contact_gate(frames)
            vel = self._free_motion(frames, geometry, coefficients).lerp(vel, gate)
            dpos = gate * dpos  # a free step moves by dt v' exactly
        pos = last[..., POS] + DT * vel + dpos
        return torch.cat([pos, vel], dim=-1).reshape(len(frames), -1)

    @staticmethod
    def change_targets(frames: torch.Tensor, targets: torch.Tensor) -> torch.Tensor:
        """What the node function must output (B, 4, 4) for ``targets`` (B, 16), before normalisation."""
        last = puck_view(frames[:, -1])
        target = targets.reshape(len(targets), N_PUCKS, len(PUCK_FIELDS))
        dvel = target[..., VEL] - last[..., VEL]
        dpos = target[..., POS] - last[..., POS] - DT * target[..., VEL]
        return torch.cat([dpos, dvel], dim=-1)

    @torch.no_grad()
    def fit_normalisation(self, inputs: torch.Tensor, targets: torch.Tensor) -> None:
        """Set the input and output normalisers from training windows ``inputs`` (N, 5, 22), ``targets`` (N, 16)."""
        inputs, targets = inputs.float(), targets.float()
        nodes = node_features(inputs).reshape(-1, NODE_FEATURES)
        edges = edge_features(inputs).reshape(-1, EDGE_FEATURES)
        change = self.change_targets(inputs, targets).reshape(-1, CHANGE_SIZE)
        for name, values in (("node", nodes), ("edge", edges), ("change", change)):
            getattr(self, f"{name}_mean").copy_(values.mean(dim=0))
            getattr(self, f"{name}_std").copy_(_std(values))
