"""Calibrate the perceiving learner: the ``segments`` inference's perceptual noise ``sigma`` against people.

Passive and random agents play one trial in each of ``--worlds`` worlds per seed, drawn as the judge draws its
held-out worlds but with another ``--world-seed`` (so the judge's own worlds are not the calibration set). The
segments observer reads each trial once: its evidence (squared error and noise term per setup, the ideal
observer's sufficient statistics) does not depend on sigma, so every sigma of the grid is scored from one pass.
Prints, per play and sigma, the force and mass accuracy at each reading time, and writes them as JSON.

    python scripts/calibrate_segments.py --worlds 20 --seeds 2 --out /tmp/w9/noisy/calibration.json
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import torch

from physlearn.experiments.pretraining import held_out_worlds
from physlearn.inference.config import InferenceConfig
from physlearn.inference.ideal import posterior_judgement
from physlearn.judge.config import JudgeConfig
from physlearn.judge.judging import trial_question
from physlearn.judge.play import play_trial
from physlearn.judge.policies import AgentSpec, build_policy
from physlearn.judge.run import build_learner, world_start
from physlearn.observer.posterior import Evidence, log_posterior_from
from physlearn.world.setups import WorldSetup

SIGMAS = (0.1, 0.2, 0.25, 0.3, 0.35, 0.4, 0.5, 0.6, 0.8, 1.0, 1.5)
READ_FRAMES = (300, 600, 1200, 1800, 2700)


def evidence_at(observer, frames: np.ndarray) -> list[Evidence]:
    """The observer's evidence after each of READ_FRAMES frames of ``frames``."""
    observer.reset()
    snapshots, seen = [], 0
    for frame in READ_FRAMES:
        observer.observe(frames[seen:frame])
        seen = frame
        snapshots.append(Evidence(observer.sq_error.copy(), observer.noise_dot.copy(), observer.frames_scored))
    return snapshots


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worlds", type=int, default=20)
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--world-seed", type=int, default=7)
    parser.add_argument("--plays", default="passive,random")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    torch.set_num_threads(1)
    config = JudgeConfig(world_seed=args.world_seed, trial_frames=max(READ_FRAMES))
    config.learner = InferenceConfig(method="segments")
    observer = build_learner(config)
    worlds = held_out_worlds(args.worlds, args.world_seed)
    setups = [WorldSetup.parse(w) for w in worlds]
    results: dict = {"sigmas": list(SIGMAS), "read_frames": list(READ_FRAMES), "worlds": worlds, "plays": {}}
    for play in args.plays.split(","):
        scores = np.zeros((len(SIGMAS), len(READ_FRAMES), 2))
        scored_frames = np.zeros(len(READ_FRAMES))
        trials, start = 0, time.time()
        for seed in range(args.seeds):
            starts = [world_start(config, k, seed) for k in range(len(worlds))]
            questions = [trial_question(k, seed) for k in range(len(worlds))]
            policy = build_policy(AgentSpec(play, play), seed, play, "")
            frames = play_trial(policy, setups, starts, questions, config.trial_frames)
            for k, truth in enumerate(setups):
                for r, evidence in enumerate(evidence_at(observer, frames[k])):
                    scored_frames[r] += evidence.frames_scored
                    for s, sigma in enumerate(SIGMAS):
                        judged = posterior_judgement(log_posterior_from(evidence, sigma, sigma), observer.space)
                        scores[s, r] = scores[s, r] + judged.score(truth)
                trials += 1
        scores /= trials
        results["plays"][play] = {
            "trials": trials,
            "seconds": time.time() - start,
            "frames_scored": (scored_frames / trials).tolist(),
            "force": {str(s): scores[i, :, 0].tolist() for i, s in enumerate(SIGMAS)},
            "mass": {str(s): scores[i, :, 1].tolist() for i, s in enumerate(SIGMAS)},
        }
        print(f"{play}: {trials} trials in {time.time() - start:.0f} s; frames scored {scored_frames / trials}")
        for i, sigma in enumerate(SIGMAS):
            cells = " ".join(f"{f}:{scores[i, r, 0]:.2f}/{scores[i, r, 1]:.2f}" for r, f in enumerate(READ_FRAMES))
            print(f"  sigma {sigma}: {cells}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(results, indent=1))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
