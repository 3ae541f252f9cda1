"""Calibrate the perceiving learner: the ``segments`` inference's perceptual noise ``sigma`` against people.

Passive and random agents play one trial in each of ``--worlds`` worlds per seed, drawn as the judge draws its
held-out worlds but with another ``--world-seed`` (so the judge's own worlds are not the calibration set). The
segments observer reads each trial once: its evidence (:meth:`SegmentObserver.evidence`: the segments' squared
error and noise term per setup, the ideal observer's sufficient statistics, and the perceived collisions' sums)
does not depend on sigma, so every sigma of the grid is scored from one pass. ``--collisions``, ``--held`` and
``--contacts`` set the observer's three flags (docs/perceiving.md); ``--collision-scales`` scores the collisions
with that multiple of the positions' sigma too (1: one perceptual noise). Prints, per play, sigma and scale, the
force and mass accuracy at each reading time, and the log scores there (the mean log probability given the six
pairs' true answers and the true heavy puck: a calibrated learner's beat the uniform prior's, -1.10 and -1.61),
with the frames scored and collisions read per trial, and writes them as JSON.

    python scripts/calibrate_segments.py --worlds 20 --seeds 2 --collisions --held --out /tmp/w10/calibration.json
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import torch

from physlearn.experiments.pretraining import held_out_worlds
from physlearn.inference.config import InferenceConfig, SegmentConfig
from physlearn.inference.ideal import posterior_judgement
from physlearn.inference.segments import SegmentEvidence
from physlearn.judge.config import JudgeConfig
from physlearn.judge.judging import trial_question
from physlearn.judge.play import play_trial
from physlearn.judge.policies import AgentSpec, build_policy
from physlearn.judge.run import build_learner, world_start
from physlearn.world.setups import WorldSetup

SIGMAS = (0.1, 0.2, 0.25, 0.3, 0.35, 0.4, 0.5, 0.6, 0.8, 1.0, 1.5)
READ_FRAMES = (300, 600, 1200, 1800, 2700)


def evidence_at(observer, frames: np.ndarray) -> list[SegmentEvidence]:
    """The observer's evidence after each of READ_FRAMES frames of ``frames``."""
    observer.reset()
    snapshots, seen = [], 0
    for frame in READ_FRAMES:
        observer.observe(frames[seen:frame])
        seen = frame
        snapshots.append(observer.evidence())
    return snapshots


def by_noise(values: np.ndarray, scales: list[float]) -> dict[str, list[float]]:
    """``values`` (scales, sigmas, reading times) keyed ``"{sigma}x{scale}"``, as the JSON holds them."""
    return {f"{s}x{scale}": values[c, i].tolist() for c, scale in enumerate(scales) for i, s in enumerate(SIGMAS)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worlds", type=int, default=20)
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--world-seed", type=int, default=7)
    parser.add_argument("--plays", default="passive,random")
    parser.add_argument("--collisions", action="store_true", help="read collisions through the noise")
    parser.add_argument("--held", action="store_true", help="segments go on while a puck is held")
    parser.add_argument(
        "--contacts", action="store_true", help="segments go on through contacts: touching pucks are driven as seen"
    )
    parser.add_argument("--collision-scales", default="1", help="comma-separated multiples of sigma for collisions")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    torch.set_num_threads(1)
    scales = [float(x) for x in args.collision_scales.split(",")]
    config = JudgeConfig(world_seed=args.world_seed, trial_frames=max(READ_FRAMES))
    config.learner = InferenceConfig(
        method="segments", segments=SegmentConfig(collisions=args.collisions, held=args.held, contacts=args.contacts)
    )
    observer = build_learner(config)
    worlds = held_out_worlds(args.worlds, args.world_seed)
    setups = [WorldSetup.parse(w) for w in worlds]
    results: dict = {
        "sigmas": list(SIGMAS),
        "collision_scales": scales,
        "read_frames": list(READ_FRAMES),
        "collisions": args.collisions,
        "held": args.held,
        "contacts": args.contacts,
        "worlds": worlds,
        "plays": {},
    }
    for play in args.plays.split(","):
        scores = np.zeros((len(scales), len(SIGMAS), len(READ_FRAMES), 2))
        log_scores = np.zeros_like(scores)
        scored_frames, collisions = np.zeros(len(READ_FRAMES)), np.zeros(len(READ_FRAMES))
        trials, start, cpu = 0, time.time(), time.process_time()
        for seed in range(args.seeds):
            starts = [world_start(config, k, seed) for k in range(len(worlds))]
            questions = [trial_question(k, seed) for k in range(len(worlds))]
            policy = build_policy(AgentSpec(play, play), seed, play, "")
            frames = play_trial(policy, setups, starts, questions, config.trial_frames)
            for k, truth in enumerate(setups):
                for r, evidence in enumerate(evidence_at(observer, frames[k])):
                    scored_frames[r] += evidence.positions.frames_scored
                    collisions[r] += evidence.collisions.collisions
                    for c, scale in enumerate(scales):
                        for s, sigma in enumerate(SIGMAS):
                            judged = posterior_judgement(evidence.log_posterior(sigma, sigma * scale), observer.space)
                            scores[c, s, r] = scores[c, s, r] + judged.score(truth)
                            pairs, heavy = judged.log_scores(truth)
                            log_scores[c, s, r] += (pairs.mean(), heavy)
                trials += 1
        scores /= trials
        log_scores /= trials
        results["plays"][play] = {
            "trials": trials,
            "seconds": time.time() - start,
            "cpu_seconds": time.process_time() - cpu,
            "frames_scored": (scored_frames / trials).tolist(),
            "collisions_read": (collisions / trials).tolist(),
            "force": by_noise(scores[..., 0], scales),
            "mass": by_noise(scores[..., 1], scales),
            "force_log_score": by_noise(log_scores[..., 0], scales),
            "mass_log_score": by_noise(log_scores[..., 1], scales),
        }
        print(
            f"{play}: {trials} trials in {time.time() - start:.0f} s ({time.process_time() - cpu:.0f} CPU s); "
            f"per trial at {list(READ_FRAMES)}: frames scored {scored_frames / trials}, collisions read "
            f"{collisions / trials}"
        )
        for c, scale in enumerate(scales):
            for i, sigma in enumerate(SIGMAS):
                cells = " ".join(
                    f"{f}:{scores[c, i, r, 0]:.2f}/{scores[c, i, r, 1]:.2f} "
                    f"(log {log_scores[c, i, r, 0]:+.2f}/{log_scores[c, i, r, 1]:+.2f})"
                    for r, f in enumerate(READ_FRAMES)
                )
                print(f"  sigma {sigma} (collisions x{scale}): {cells}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(results, indent=1))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
