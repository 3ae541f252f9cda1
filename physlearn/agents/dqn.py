"""Q-learning for the RQN with a target network (dissertation 4.4, 6.3), on minibatches from replay.

Loss: the dissertation's ``1/2 (Q(s,a) - (r + gamma max_a' Q_target(s',a')))^2`` (semi-gradient), or the
Huber form of it (``huber: true``, the default: the same gradient for TD errors below 1, clipped
above, which keeps early updates on the +5 catch from swamping the rest). ``double: true`` picks
``a'`` with the online network and values it with the target (Double DQN). A catch ends the
episode (no bootstrap); the 500-action limit is a time limit, so it bootstraps.
"""

from __future__ import annotations

import copy

import torch
from torch import nn

from physlearn.agents.config import AgentConfig
from physlearn.agents.rqn import RQNetwork, check_shape
from physlearn.devices import cpu_copy
from physlearn.errors import InputError
from physlearn.replay import ReplayBatch
from physlearn.runs import load_checkpoint


class DQNLearner:
    """Owns the online and target RQN and the optimiser; ``update_from_batch`` does one minibatch update."""

    def __init__(self, config: AgentConfig | None = None, seed: int = 0, device: torch.device | str = "cpu"):
        self.config = config if config is not None else AgentConfig()
        #: Where the networks and the updates live; published weights are CPU copies whatever it is.
        self.device = torch.device(device)
        torch.manual_seed(seed)
        self.network = RQNetwork(self.config.hidden).to(self.device)
        self.target = copy.deepcopy(self.network)
        self.target.requires_grad_(False)
        self.optimizer = torch.optim.Adam(self.network.parameters(), lr=self.config.lr)
        self.updates = 0
        #: Target-network copies made (one every ``target_update_every`` updates).
        self.target_copies = 0

    def update_from_batch(self, batch: ReplayBatch) -> dict[str, float]:
        """One update on ``batch``; returns its metrics (``agent/td_loss``, ``agent/q_mean``)."""
        c = self.config
        d = self.device
        states = torch.as_tensor(batch.states, dtype=torch.float32, device=d)
        next_states = torch.as_tensor(batch.next_states, dtype=torch.float32, device=d)
        actions = torch.as_tensor(batch.actions, dtype=torch.int64, device=d)
        rewards = torch.as_tensor(batch.rewards, dtype=torch.float32, device=d)
        terminals = torch.as_tensor(batch.terminals, dtype=torch.float32, device=d)
        with torch.no_grad():
            target_q = self.target(next_states)
            if c.double:
                best = self.network(next_states).argmax(dim=1, keepdim=True)
                next_value = target_q.gather(1, best).squeeze(1)
            else:
                next_value = target_q.max(dim=1).values
            target = rewards + c.gamma * (1.0 - terminals) * next_value
        q = self.network(states).gather(1, actions[:, None]).squeeze(1)
        error = q - target
        loss = nn.functional.smooth_l1_loss(q, target) if c.huber else 0.5 * (error**2).mean()
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        if c.grad_clip > 0:
            nn.utils.clip_grad_norm_(self.network.parameters(), c.grad_clip)
        self.optimizer.step()
        self.updates += 1
        if self.updates % c.target_update_every == 0:
            self.target.load_state_dict(self.network.state_dict())
            self.target_copies += 1
        return {"agent/td_loss": float(loss.detach()), "agent/q_mean": float(q.mean().detach())}

    def get_weights(self) -> dict[str, torch.Tensor]:
        """The online network's weights (what actors act with), detached CPU copies (workers act on the CPU)."""
        return cpu_copy(self.network.state_dict())

    def get_state(self) -> dict:
        """Online and target networks and the optimiser, as CPU copies (a checkpoint loads on either device)."""
        state = {"network": self.network.state_dict(), "target": self.target.state_dict()}
        return cpu_copy({**state, "optimizer": self.optimizer.state_dict()})

    def set_state(self, state: dict) -> None:
        """Load networks and optimiser; the learning rate stays this config's ``lr``.

        An optimiser's state dict carries the learning rate it was saved with, so loading a catch agent
        trained at another rate would silently override ``agent.lr`` (the rate of the run that loads it).
        """
        self.network.load_state_dict(state["network"])
        self.target.load_state_dict(state["target"])
        self.optimizer.load_state_dict(state["optimizer"])
        for group in self.optimizer.param_groups:
            group["lr"] = self.config.lr


def load_learner_checkpoint(learner: DQNLearner, path) -> dict:
    """Load a catch-agent (or any RQN learner) checkpoint into ``learner``; returns its metadata.

    A file that is not such a checkpoint, or one whose network has another hidden size than the
    config's ``agent.hidden`` (or another input width), raises :class:`~physlearn.errors.InputError` naming the file.
    """
    tensors, meta = load_checkpoint(path)
    if "network" not in tensors:
        raise InputError(str(path), "is not a catch-agent checkpoint (no network)")
    check_shape(tensors["network"], learner.config.hidden, str(path))
    try:
        learner.set_state(tensors)
    except (RuntimeError, KeyError, ValueError) as exc:
        raise InputError(str(path), f"does not match the network ({type(exc).__name__})") from None
    return meta
