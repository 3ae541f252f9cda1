"""Curiosity training with Stable-Baselines3 on the PuckWorld env: PPO rewarded by the world predictor's loss drop.

    pip install 'physlearn[sb3]'
    python -m physlearn.examples.curiosity_sb3 --steps 20000
    python -m physlearn.examples.curiosity_sb3 --predictor runs/main/pretrain/predictor/checkpoints/latest.pt

The agent plays one world (``physlearn train``'s default setup unless ``--setup``) through
:class:`~physlearn.envs.curiosity.CuriosityReward`: its reward is the loss drop of an online world predictor that
learns from every frame it plays (the concurrent framework's reward, dissertation 5.2), with the catch + approach
reward at ``--extrinsic-weight`` (0 by default: curiosity alone) and lambda_r the comparison's for that reward
(``concurrent_intrinsic``: loss drops are small numbers). Without ``--predictor`` the predictor starts
untrained. One predictor serves every env of the vector env (SB3's ``DummyVecEnv`` runs them in this process), so
it learns from all of them, as the actor-learner's does. Each rollout prints its mean intrinsic reward and the
predictor's mean loss.
"""

from __future__ import annotations

import argparse
import json
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

import physlearn  # noqa: F401  registers the env ids
from physlearn.envs.curiosity import CuriosityReward
from physlearn.envs.wrappers import FlatObservation
from physlearn.experiments.config import CompareConfig
from physlearn.models.factory import ModelConfig
from physlearn.models.lstm import WorldPredictor
from physlearn.training.active_config import ActiveConfig
from physlearn.training.predictor_reward import PredictorReward

#: The world the agent is curious about by default: the one ``physlearn train`` learns.
DEFAULT_SETUP = ActiveConfig().setup
#: lambda_r of the loss-drop reward, free and holding: the comparison's concurrent framework's.
LAMBDAS = {
    "lambda_free": CompareConfig().concurrent_intrinsic.lambda_free,
    "lambda_held": CompareConfig().concurrent_intrinsic.lambda_held,
}


@dataclass
class CuriosityRun:
    """What :func:`train` returns: the trained model, the reward signal (its predictor) and per-step records."""

    model: Any
    signal: PredictorReward
    #: Per env step (all envs): the reward SB3 saw, the intrinsic and extrinsic parts, the predictor's loss.
    steps: list[dict[str, float]] = field(default_factory=list)


def make_env(
    signal: PredictorReward,
    setup: list | None = None,
    max_actions: int = 360,
    extrinsic_weight: float = 0.0,
    intrinsic_weight: float = 1.0,
) -> gym.Env:
    """One env for SB3: the curiosity wrapper on the (5, 22) frames, then flattened to (110,) for ``MlpPolicy``."""
    env = gym.make("physlearn/PuckWorld-v0", setup=setup, max_actions=max_actions)
    curious = CuriosityReward(env, signal, extrinsic_weight=extrinsic_weight, intrinsic_weight=intrinsic_weight)
    return FlatObservation(curious)


def train(
    steps: int,
    *,
    predictor: str | None = None,
    setup: list | None = DEFAULT_SETUP,
    n_envs: int = 2,
    n_steps: int = 128,
    max_actions: int = 360,
    extrinsic_weight: float = 0.0,
    seed: int = 0,
    log: Any = None,
) -> CuriosityRun:
    """PPO for ``steps`` env steps (all envs) on the curiosity reward; ``log(line)`` gets a line per rollout."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import DummyVecEnv

    if predictor:
        signal = PredictorReward.from_checkpoint(predictor, "loss_drop", seed=seed, **LAMBDAS)
    else:
        signal = PredictorReward.fresh(WorldPredictor(ModelConfig()), "loss_drop", seed=seed, **LAMBDAS)
    envs = DummyVecEnv(
        [lambda: make_env(signal, setup, max_actions, extrinsic_weight) for _ in range(n_envs)]  # one shared signal
    )
    envs.seed(seed)
    run = CuriosityRun(PPO("MlpPolicy", envs, n_steps=n_steps, batch_size=64, n_epochs=4, seed=seed), signal)

    class Record(BaseCallback):
        def _on_step(self) -> bool:
            for reward, info in zip(self.locals["rewards"], self.locals["infos"]):
                run.steps.append(
                    {
                        "reward": float(reward),
                        "intrinsic_reward": info["intrinsic_reward"],
                        "extrinsic_reward": info["extrinsic_reward"],
                        "predictor_loss": info["predictor_loss_before"],
                    }
                )
            return True

        def _on_rollout_end(self) -> None:
            if log is not None:
                last = run.steps[-n_steps * n_envs :]
                intrinsic = np.mean([s["intrinsic_reward"] for s in last])
                loss = np.mean([s["predictor_loss"] for s in last])
                log(f"steps {len(run.steps)}: mean intrinsic reward {intrinsic:.3g}, predictor loss {loss:.4g}")

    run.model.learn(total_timesteps=steps, callback=Record())
    return run


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=20_000, help="env steps (actions) over all envs")
    parser.add_argument("--predictor", help="a predictor checkpoint to continue (default: an untrained one)")
    parser.add_argument("--setup", type=json.loads, default=DEFAULT_SETUP, help="the world setup, as JSON")
    parser.add_argument("--envs", type=int, default=2, help="envs in the vector env")
    parser.add_argument("--extrinsic-weight", type=float, default=0.0, help="weight of the catch + approach reward")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    import torch

    torch.set_num_threads(1)  # updates of 5 samples and a small policy: more threads only contend
    run = train(
        args.steps,
        predictor=args.predictor,
        setup=args.setup,
        n_envs=args.envs,
        extrinsic_weight=args.extrinsic_weight,
        seed=args.seed,
        log=lambda line: print(line, flush=True),
    )
    print(f"predictor updates: {run.signal.predictor.updates}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
