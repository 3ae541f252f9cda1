"""``physlearn bench infogain``: training with the information-gain reward against the concurrent framework.

Both run :class:`~physlearn.training.active.ActiveTrainer` end to end on the actor-learner loop (Ray rollout
workers of 64 worlds, the learner in this process, 2 cores in all) and count env frames per second of wall
time where every frame is simulated, trained on by the predictor (batch 1024) and fed to the RQN:

* **infogain**: each rollout worker also keeps one posterior per world over ``intrinsic.info_gain_hypotheses``
  setups (default 64, the true one included) and replays every frame under each of them for the reward;
* **concurrent**: the same loop, rewarded by the predictor's loss drop (no observer).

The ratio says what the observer costs; the target is infogain at 1,000 env frames/s or more on 2 cores.
Wall-clock rates depend on what else the machine runs, so the bench also reports the observer alone, in env
frames per CPU-second of one thread (:class:`~physlearn.observer.play.InfoGain` on 64 worlds of interactive
trials), and the load average it ran under.
The predictor and agent start untrained (speed does not depend on their weights).
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from physlearn.bench import Deadline, print_result, print_table
from physlearn.bench.concurrent import fresh_predictor
from physlearn.config import load_config
from physlearn.observer.play import InfoGain, hypothesis_sample
from physlearn.observer.trials import make_trials
from physlearn.ray_session import init_ray
from physlearn.training.active import ActiveConfig, ActiveTrainer
from physlearn.training.intrinsic import IntrinsicConfig
from physlearn.world.constants import FRAMES_PER_ACTION, OPENING_FRAMES

#: Worlds and actions of the observer-alone measurement.
OBSERVER_WORLDS = 64
OBSERVER_ACTIONS = 60


def trainer_fps(method: str, seconds: float, seed: int, predictor: str, run_dir: Path, workers: int) -> float:
    """Env frames of experience per wall second of ``method`` on the actor-learner loop."""
    config = load_config(
        ActiveConfig,
        None,
        [
            f"method={method}",
            f"seed={seed}",
            f"run_dir={run_dir}",
            f"predictor.checkpoint={predictor}",
            "predictor.batch_size=1024",
            f"rollout.workers={workers}",
            "frames=1000000000",
            "eval_every=1000000000",
            "test_trials=1",
            "test_samples=100",
            "rqn.learn_start=1000",
            "loop.checkpoint_every_s=0",
            "loop.log_every_s=1000000",
        ],
    )
    result = ActiveTrainer.from_config(config, run=None).train(stop=Deadline(seconds))
    return result.progress.frames / result.counters.seconds


def observer_frames_per_cpu_second(seed: int) -> float:
    """Env frames per CPU-second of this thread of the info-gain observer alone (its default hypotheses)."""
    config = IntrinsicConfig()
    frames, setups = make_trials(OBSERVER_WORLDS, OPENING_FRAMES + OBSERVER_ACTIONS * FRAMES_PER_ACTION, True, seed)
    space = hypothesis_sample(setups[0], config.info_gain_hypotheses, seed)
    gain = InfoGain(OBSERVER_WORLDS, config.observer, space)
    gain.begin(frames[:, :OPENING_FRAMES])
    every = np.ones(OBSERVER_WORLDS, dtype=bool)
    start = time.thread_time()
    for a in range(OBSERVER_ACTIONS):
        begin = OPENING_FRAMES + a * FRAMES_PER_ACTION
        gain.rewards(frames[:, begin : begin + FRAMES_PER_ACTION], every)
    return OBSERVER_WORLDS * OBSERVER_ACTIONS * FRAMES_PER_ACTION / (time.thread_time() - start)


def run(args) -> int:
    seconds = args.seconds if args.seconds is not None else 30.0
    torch.set_num_threads(1)
    init_ray(2)
    rows = []
    with tempfile.TemporaryDirectory(prefix="physlearn-bench-") as tmp:
        predictor = fresh_predictor(Path(tmp))
        print(f"bench infogain: {seconds:g} s each; Ray rollout workers of 64 worlds + the learner, on 2 cores")
        for workers in (1, 2):
            for method in ("infogain", "concurrent"):
                fps = trainer_fps(method, seconds, args.seed, predictor, Path(tmp) / f"{method}{workers}", workers)
                rows.append((method, workers, fps))
    print_table(["method", "workers", "env frames/s (simulated, trained on, fed to the RQN)"], rows)
    observer = observer_frames_per_cpu_second(args.seed)
    load = os.getloadavg()[0]
    print(f"observer alone: {observer:,.0f} env frames per CPU-second of one thread; load average {load:.1f}")
    best = {m: max(f for name, _, f in rows if name == m) for m in ("infogain", "concurrent")}
    print_result(
        {
            "bench": "infogain",
            "infogain_fps": round(best["infogain"], 1),
            "concurrent_fps": round(best["concurrent"], 1),
            "ratio": round(best["infogain"] / best["concurrent"], 3),
            "per_workers": {f"{m}_{w}": round(f, 1) for m, w, f in rows},
            "observer_frames_per_cpu_s": round(observer, 1),
            "load_average": round(load, 1),
        }
    )
    return 0
