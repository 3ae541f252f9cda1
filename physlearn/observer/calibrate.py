"""Calibrating the observer: accuracy against sigma after passive and interactive trials, and reliability.

``python -m physlearn.observer.calibrate --out runs/observer/calibration`` simulates trial sets in known
setups (uniform over the 3,645), scores each over all setups once, keeps the sufficient statistics A and
B (:mod:`physlearn.observer.posterior`) at a few frame counts, and writes one ``.npz`` per trial (so an
interrupted run resumes). ``--report`` then prints the tables the README shows: force and mass accuracy
against sigma for each set, and the reliability of the pair-force marginals at the chosen sigma. The
sigma sweep re-scores the same simulations with the same standard-normal noise draw scaled by each sigma.
"""

from __future__ import annotations

import argparse
import itertools
import json
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np

from physlearn.observer.config import DEFAULT_SEGMENT_FRAMES, DEFAULT_SIGMA, ObserverConfig
from physlearn.observer.hypotheses import HypothesisSpace, full_space
from physlearn.observer.posterior import Evidence, Posterior, judge, log_posterior_from
from physlearn.observer.strategies import CODES, people, tally
from physlearn.observer.trials import make_trials
from physlearn.paths import BOX2D_DEV_TRIALS, BOX2D_TRAJECTORIES
from physlearn.world.fidelity import load_reference_cases
from physlearn.world.setups import WorldSetup
from physlearn.world.trials import TrialSpec, replay


@dataclass(frozen=True)
class TrialSet:
    """One calibration set: ``trials`` trials of ``frames`` frames, passive or played by the random interactor."""

    name: str
    trials: int
    frames: int
    interactive: bool
    seed: int
    #: Frame counts at which the evidence is kept (the last is the whole trial).
    checkpoints: tuple[int, ...]


#: Sized for a shared 2-core machine (about 15 CPU-seconds per 1,800-frame trial over all setups).
SETS = {
    "passive": TrialSet("passive", 16, 1800, False, 10, (300, 600, 900, 1200, 1800)),
    "active": TrialSet("active", 16, 1800, True, 10, (300, 600, 900, 1200, 1800)),
    "short_passive": TrialSet("short_passive", 100, 120, False, 20, (30, 60, 120)),
    "short_active": TrialSet("short_active", 100, 120, True, 20, (30, 60, 120)),
}
SIGMAS = (0.05, 0.1, 0.2, 0.3, 0.5, 0.75, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0)
#: The inner edges of the reliability tables' confidence bins (the outer ones are 1/3 and 1).
RELIABILITY_EDGES = (0.4, 0.5, 0.7, 0.9, 0.99)
#: Where the short trials' posteriors are informative, for a second reliability table.
RELIABILITY_SIGMA_SHORT = 0.3


@cache
def _trials(spec: TrialSet) -> tuple[np.ndarray, list]:
    return make_trials(spec.trials, spec.frames, spec.interactive, spec.seed)


def score_trial(
    path: Path,
    frames: np.ndarray,
    checkpoints: Sequence[int],
    truth: WorldSetup,
    space: HypothesisSpace,
    seed: int,
    segment_frames: int = DEFAULT_SEGMENT_FRAMES,
    kind: str = "",
) -> None:
    """Score one trial's ``frames`` over every setup of ``space`` and write the evidence to ``path`` (``.npz``).

    The sufficient statistics (squared error, noise dot product) are kept after each frame count in
    ``checkpoints``, with the true setup's index in ``space`` and the frames; the file is written whole to a
    temporary name and then renamed, so a file on disk is a finished trial and an interrupted run resumes.
    ``seed`` draws the perception noise; ``kind`` (a reference case's: passive, random, grab) is kept with it.
    """
    posterior = Posterior(ObserverConfig(segment_frames=segment_frames, seed=seed), space)
    sq, dot, done = [], [], 0
    for stop in checkpoints:
        posterior.observe(frames[done:stop])
        done = stop
        sq.append(posterior.sq_error.copy())
        dot.append(posterior.noise_dot.copy())
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez(
        tmp,
        sq_error=np.array(sq),
        noise_dot=np.array(dot),
        checkpoints=np.array(checkpoints),
        truth=space.index(truth),
        frames=frames,
        kind=np.array(kind),
    )
    tmp.replace(path)


def run_set(spec: TrialSet, out: Path, segment_frames: int = DEFAULT_SEGMENT_FRAMES, limit: int | None = None) -> None:
    """Score every trial of ``spec`` not yet on disk; one ``{name}_{k:04d}.npz`` per trial."""
    out.mkdir(parents=True, exist_ok=True)
    frames, setups = _trials(spec)
    space = full_space()
    for k in range(spec.trials if limit is None else min(limit, spec.trials)):
        path = out / f"{spec.name}_{k:04d}.npz"
        if path.exists():
            continue
        score_trial(path, frames[k], spec.checkpoints, setups[k], space, spec.seed * 100_000 + k, segment_frames)
        print(f"{spec.name} {k + 1}/{spec.trials}", flush=True)


def load_set(out: Path, name: str) -> list[dict]:
    return [dict(np.load(path)) for path in sorted(out.glob(f"{name}_[0-9][0-9][0-9][0-9].npz"))]


def judgements(results: list[dict], sigma: float, checkpoint: int = -1) -> list:
    space = full_space()
    out = []
    for r in results:
        evidence = Evidence(r["sq_error"][checkpoint], r["noise_dot"][checkpoint], int(r["checkpoints"][checkpoint]))
        out.append(judge(log_posterior_from(evidence, sigma, sigma), space, space.setups[int(r["truth"])]))
    return out


def accuracy(results: list[dict], sigma: float, checkpoint: int = -1) -> dict:
    js = judgements(results, sigma, checkpoint)
    return {
        "trials": len(js),
        "force_accuracy": float(np.mean([j.force_correct.mean() for j in js])),
        "mass_accuracy": float(np.mean([j.mass_correct for j in js])),
        "mean_p_true": float(np.mean([j.p_true for j in js])),
        "mean_entropy": float(np.mean([j.entropy for j in js])),
    }


def reliability(results: list[dict], sigma: float, edges=RELIABILITY_EDGES) -> list[dict]:
    """Pair questions binned by the probability their answer (the marginal's MAP) gets: how often it is right.

    Each row also gives the mean probability the marginal gave the true force. A calibrated observer's
    accuracy in a bin matches the bin's mean confidence.
    """
    js = judgements(results, sigma)
    conf = np.concatenate([j.force_marginals.max(axis=1) for j in js])
    right = np.concatenate([j.force_correct for j in js])
    p_true = np.concatenate([j.p_true_force for j in js])
    return confidence_bins(conf, right, p_true, edges)


def confidence_bins(conf: np.ndarray, right: np.ndarray, p_true: np.ndarray, edges=RELIABILITY_EDGES) -> list[dict]:
    """The rows of :func:`reliability`: every question in exactly one bin of ``[1/3, edges..., 1]``.

    The bins are cut at the inner ``edges`` only: a marginal's largest value is 1/3 to 1 in exact arithmetic,
    but its float sum can pass 1 by an ulp or two (a near-certain answer), and such a question belongs in
    the top bin, not outside every bin.
    """
    bins = np.searchsorted(np.asarray(edges), conf, side="right")
    bounds = (1.0 / 3.0,) + tuple(edges) + (1.0,)
    rows = []
    for k, (low, high) in enumerate(itertools.pairwise(bounds)):
        inside = bins == k
        if inside.any():
            rows.append(
                {
                    "confidence": f"{low:.2f}-{high:.2f}",
                    "questions": int(inside.sum()),
                    "mean_confidence": float(conf[inside].mean()),
                    "map_right": float(right[inside].mean()),
                    "mean_p_true": float(p_true[inside].mean()),
                }
            )
    return rows


#: The reference sets --reference scores, each beside this simulator's replay of the same specs ("NAME_replay").
REFERENCE_SETS = {"box2d": BOX2D_TRAJECTORIES, "box2d_dev": BOX2D_DEV_TRIALS}
#: The sigmas of the per-kind mismatch table: nearly noiseless, and the calibrated default.
MISMATCH_SIGMAS = (0.05, DEFAULT_SIGMA)


def _by_kind(results: list[dict]) -> dict:
    """Accuracy per reference kind (passive, random, grab) at MISMATCH_SIGMAS."""
    kinds = sorted({str(r.get("kind", "")) for r in results} - {""})
    return {
        kind: {str(s): accuracy([r for r in results if str(r.get("kind", "")) == kind], s) for s in MISMATCH_SIGMAS}
        for kind in kinds
    }


def report(out: Path, sigma: float) -> dict:
    """Print the README's tables from the trials on disk; returns them as one dict."""
    tables: dict = {"sigma": sigma, "accuracy_vs_sigma": {}, "by_frames": {}, "by_kind": {}}
    references = [n for name in REFERENCE_SETS for n in (name, f"{name}_replay")]
    for name in (*SETS, *references):
        results = load_set(out, name)
        if not results:
            continue
        tables["accuracy_vs_sigma"][name] = {str(s): accuracy(results, s) for s in SIGMAS}
        if name in references:
            tables["by_kind"][name] = _by_kind(results)
        tables["by_frames"][name] = {
            int(c): accuracy(results, sigma, k) for k, c in enumerate(results[0]["checkpoints"])
        }
    short = load_set(out, "short_passive") + load_set(out, "short_active")
    long = load_set(out, "passive") + load_set(out, "active")
    for name, results, at in (
        ("short", short, sigma),
        ("short", short, RELIABILITY_SIGMA_SHORT),
        ("long", long, sigma),
    ):
        if results:
            tables[f"reliability_{name}_sigma_{at:g}"] = {"trials": len(results), "rows": reliability(results, at)}
    print(json.dumps(tables, indent=1))
    return tables


def run_reference(out: Path, segment_frames: int = DEFAULT_SEGMENT_FRAMES, name: str = "box2d") -> None:
    """Score the reference Box2D trials of ``REFERENCE_SETS[name]``, and this simulator's replay of the same specs.

    The Box2D frames are the world as another engine computes it: the gap between the two sets'
    accuracies is the price of the observer's model mismatch. Files ``{name}_{k}.npz`` and
    ``{name}_replay_{k}.npz``, each with its case's kind; checkpoints at 300 frames and the whole trial.
    """

    cases = load_reference_cases(REFERENCE_SETS[name])
    specs = [TrialSpec.parse(case, f"case[{k}]") for k, case in enumerate(cases)]
    space = full_space()
    out.mkdir(parents=True, exist_ok=True)
    sources = {name: [np.asarray(c["frames"], dtype=float) for c in cases], f"{name}_replay": replay(specs)}
    for k, spec in enumerate(specs):
        for source, trials in sources.items():
            path = out / f"{source}_{k:04d}.npz"
            if path.exists():
                continue
            frames = trials[k]
            checkpoints = sorted({min(300, len(frames)), len(frames)})
            kind = str(cases[k].get("kind", ""))
            score_trial(path, frames, checkpoints, spec.setup, space, k, segment_frames, kind)
            print(f"{source} {k + 1}/{len(specs)}", flush=True)


def strategy_table(trials: int = 100, seed: int = 30) -> dict:
    """Bramley's codes for the random interactor's control periods beside people's: the README's table."""

    frames, _ = make_trials(trials, 1800, True, seed)
    ours = tally(frames)
    theirs = people()["control_periods"]
    force, mass = theirs["force_question"], theirs["mass_question"]
    print("| code | random interactor | people, force question | people, mass question |")
    print("|---|---|---|---|")
    for code in CODES:
        print(f"| {code} | {ours['share'][code]:.3f} | {force['share'][code]:.3f} | {mass['share'][code]:.3f} |")
    print(f"| control periods per trial | {ours['per_trial']:.2f} | {force['per_trial']} | {mass['per_trial']} |")
    print(
        f"| control periods | {ours['control_periods']} ({ours['trials']} trials) | {force['total']} | {mass['total']} "
        "|"
    )
    return ours


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m physlearn.observer.calibrate", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument(
        "--out", type=Path, default=Path("runs/observer/calibration"), help="folder of per-trial results"
    )
    parser.add_argument("--sets", nargs="+", choices=list(SETS), default=list(SETS), help="which sets to score")
    parser.add_argument("--limit", type=int, default=None, help="score at most this many trials per set")
    parser.add_argument(
        "--report", action="store_true", help="print the tables from what is on disk instead of scoring"
    )
    parser.add_argument(
        "--sigma", type=float, default=DEFAULT_SIGMA, help="sigma for the per-frame and reliability tables"
    )
    parser.add_argument(
        "--reference",
        nargs="?",
        const="box2d",
        choices=list(REFERENCE_SETS),
        help="score a reference Box2D set (and its replay here): box2d, the 15 public cases (the default), or "
        "box2d_dev, the 60 development cases",
    )
    parser.add_argument("--strategies", action="store_true", help="print the random interactor's strategy table")
    args = parser.parse_args(argv)
    if args.strategies:
        strategy_table()
        return 0
    if args.reference:
        run_reference(args.out, name=args.reference)
        return 0
    if args.report:
        report(args.out, args.sigma)
        return 0
    # Interleave the sets trial by trial, so a partial run has as many of each.
    step = 1
    longest = max(SETS[name].trials for name in args.sets)
    for upto in range(step, longest + step, step):
        for name in args.sets:
            run_set(SETS[name], args.out, limit=min(upto, args.limit) if args.limit else upto)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
