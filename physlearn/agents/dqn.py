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
from physlearn.world.cursor import N_ACTIONS

#: Adam as one fused kernel over all parameters (CPU and CUDA, float32): the same update rule as the default
#: per-parameter loop, a tenth of its small ops (on the 2-core machine 0.08 ms a step against 0.25 ms).
FUSED_ADAM = True


class PairedQ:
    """The target's and the online network's Q-values on the same states from one network twice as wide.

    Double DQN evaluates both networks on the next states. On a CPU each LSTM call has a fixed cost, so the two are
    run as one RQN whose LSTM has both hidden states side by side: every gate's weights hold the target's block and
    the online network's block on the diagonal and zeros off it, so each half of the wide hidden state is exactly
    its network's, and the head reads each half into its own six Q-values (at hidden 22 and batch 512: 1.8 ms
    against 2 x 1.15 ms). The wide network is a copy of the online one with its LSTM and head widened, so its input
    preparation is the RQN's own. Both blocks are copied in before every evaluation (ten small copies), so the
    values are the two networks' as they are now, whatever changed them.
    """

    def __init__(self, network: RQNetwork):
        lstm, head = network.lstm, network.head
        self.hidden, self.actions, inputs = lstm.hidden_size, head.out_features, lstm.input_size
        self.wide = copy.deepcopy(network)
        device = next(network.parameters()).device
        with torch.random.fork_rng(devices=[]):  # their random initial weights are overwritten: leave the seed's
            self.wide.lstm = nn.LSTM(inputs, 2 * self.hidden, batch_first=True).to(device)  # stream as it was
            self.wide.head = nn.Linear(2 * self.hidden, 2 * self.actions).to(device)
        self.wide.requires_grad_(False)
        with torch.no_grad():  # the off-diagonal blocks stay zero: only the diagonal ones are ever written
            self.wide.lstm.weight_hh_l0.zero_()
            self.wide.head.weight.zero_()

    def _write(self, side: int, network: RQNetwork) -> None:
        h, a, lstm, wide = self.hidden, self.actions, network.lstm, self.wide.lstm
        # wide gate rows: (gate i/f/g/o, side, unit); wide hidden columns: (side, unit)
        wide.weight_ih_l0.view(4, 2, h, -1)[:, side].copy_(lstm.weight_ih_l0.view(4, h, -1))
        wide.weight_hh_l0.view(4, 2, h, 2, h)[:, side, :, side].copy_(lstm.weight_hh_l0.view(4, h, h))
        wide.bias_ih_l0.view(4, 2, h)[:, side].copy_(lstm.bias_ih_l0.view(4, h))
        wide.bias_hh_l0.view(4, 2, h)[:, side].copy_(lstm.bias_hh_l0.view(4, h))
        self.wide.head.weight.view(2, a, 2, h)[side, :, side].copy_(network.head.weight)
        self.wide.head.bias.view(2, a)[side].copy_(network.head.bias)

    @torch.no_grad()
    def __call__(
        self, target: RQNetwork, online: RQNetwork, states: torch.Tensor, encoded: bool = False
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """(Q_target(states), Q_online(states)), each (B, 6); ``encoded``: states are the LSTM's inputs."""
        self._write(0, target)
        self._write(1, online)
        q = self.wide(states, encoded)
        return q[:, : self.actions], q[:, self.actions :]


class DQNLearner:
    """Owns the online and target RQN and the optimiser; ``update_from_batch`` does one minibatch update."""

    def __init__(
        self,
        config: AgentConfig | None = None,
        seed: int = 0,
        device: torch.device | str = "cpu",
        context: int = 0,
        actions: int = N_ACTIONS,
    ):
        self.config = config if config is not None else AgentConfig()
        #: Columns each state frame carries after its 22 (:class:`~physlearn.agents.rqn.RQNetwork`).
        self.context = context
        #: Q-values the networks give: the six primitive actions, or an experimenter's skills.
        self.actions = actions
        #: Where the networks and the updates live; published weights are CPU copies whatever it is.
        self.device = torch.device(device)
        torch.manual_seed(seed)
        self.network = RQNetwork(self.config.hidden, context, actions).to(self.device)
        self.target = copy.deepcopy(self.network)
        self.target.requires_grad_(False)
        #: The online network's parameters, listed once (the gradient clip and Adam take them every update).
        self.online_parameters = list(self.network.parameters())
        self.optimizer = torch.optim.Adam(self.online_parameters, lr=self.config.lr, fused=FUSED_ADAM)
        #: Double DQN's two evaluations of the next states, in one LSTM call.
        self.paired = PairedQ(self.network)
        self.updates = 0
        #: Target-network copies made (one every ``target_update_every`` updates).
        self.target_copies = 0

    def update_from_batch(self, batch: ReplayBatch) -> dict[str, float]:
        """One update on ``batch``; returns its metrics (``agent/td_loss``, ``agent/q_mean``).

        The loss, the targets and the optimiser are the module doc's; the update is written for speed on a
        CPU learner, where most of its ~6 ms at batch 512 are oneDNN's LSTM calls (forward passes and the backward
        pass) and the rest many small ops of a few microseconds each: Double DQN's two no-grad passes over the
        next states are one call (:class:`PairedQ`), the target is one ``addcmul``, the clip and Adam each run
        fused over all parameters. A batch from an encoding replay (``batch.encoded``, the trainer's) holds the
        LSTM's inputs, so the networks skip computing them from the frames.
        ``tests/agents/test_dqn_update.py`` checks it against a plain update written out in full.
        """
        c = self.config
        d = self.device
        states = torch.as_tensor(batch.states, dtype=torch.float32, device=d)
        next_states = torch.as_tensor(batch.next_states, dtype=torch.float32, device=d)
        actions = torch.as_tensor(batch.actions, dtype=torch.int64, device=d)
        rewards = torch.as_tensor(batch.rewards, dtype=torch.float32, device=d)
        terminals = torch.as_tensor(batch.terminals, dtype=torch.float32, device=d)
        encoded = batch.encoded
        with torch.no_grad():
            if c.double:
                target_q, online_q = self.paired(self.target, self.network, next_states, encoded)
                next_value = target_q.gather(1, online_q.argmax(dim=1, keepdim=True)).squeeze(1)
            else:
                next_value = self.target(next_states, encoded).amax(dim=1)
            # r + gamma (1 - terminal) max_a' Q(s', a'): a catch (terminal 1) does not bootstrap
            target = torch.addcmul(rewards, 1.0 - terminals, next_value, value=c.gamma)
        q = self.network(states, encoded).gather(1, actions[:, None]).squeeze(1)
        if c.huber:
            loss = nn.functional.smooth_l1_loss(q, target)
        else:
            loss = 0.5 * nn.functional.mse_loss(q, target)
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        if c.grad_clip > 0:
            nn.utils.clip_grad_norm_(self.online_parameters, c.grad_clip, foreach=True)
        self.optimizer.step()
        self.updates += 1
        if self.updates % c.target_update_every == 0:
            self.target.load_state_dict(self.network.state_dict())
            self.target_copies += 1
        return {"agent/td_loss": loss.item(), "agent/q_mean": q.detach().mean().item()}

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
        trained at another rate would silently override ``agent.lr`` (the rate of the run that loads it). It also
        carries whether its Adam ran fused (a checkpoint from before :data:`FUSED_ADAM`: not), kept as this
        learner's too.
        """
        self.network.load_state_dict(state["network"])
        self.target.load_state_dict(state["target"])
        saved = state["optimizer"]
        # set before loading, so that the load puts Adam's step counts where the fused kernel wants them
        groups = [{**group, "lr": self.config.lr, "fused": FUSED_ADAM} for group in saved["param_groups"]]
        self.optimizer.load_state_dict({**saved, "param_groups": groups})


def load_learner_checkpoint(learner: DQNLearner, path) -> dict:
    """Load a catch-agent (or any RQN learner) checkpoint into ``learner``; returns its metadata.

    A file that is not such a checkpoint, or one whose network has another hidden size than the
    config's ``agent.hidden`` (or another input width), raises :class:`~physlearn.errors.InputError` naming the file.
    """
    tensors, meta = load_checkpoint(path)
    if "network" not in tensors:
        raise InputError(str(path), "is not a catch-agent checkpoint (no network)")
    check_shape(tensors["network"], learner.config.hidden, str(path), learner.context, learner.actions)
    try:
        learner.set_state(tensors)
    except (RuntimeError, KeyError, ValueError) as exc:
        raise InputError(str(path), f"does not match the network ({type(exc).__name__})") from None
    return meta
