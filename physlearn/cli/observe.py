"""``physlearn observe FRAMES [--truth SETUPS.json] [--out posterior.json]``: the ideal observer's posterior.

FRAMES is a ``.npy`` of frames (N, T, 22) or (T, 22) in the project's layout, a trial-spec JSON as
``physlearn simulate`` takes (replayed first; its setups are the truth), or a data-set directory as
``physlearn data generate`` writes (its manifest's setups are the truth). For every trial the observer
scores all 3,645 setups and prints the MAP setup, the probability of the
truth (when known), the posterior's entropy in nats and the marginals of each pair force and of the heavy
puck. ``--truth`` (a JSON list of setups, one per trial) gives or overrides the truth; when a truth is
known the last line of stdout is one JSON object with the trials, force and mass accuracy (each question
answered by its marginal's most probable value), mean p(truth) and mean entropy.

The observer sees puck positions through Gaussian noise of ``--sigma`` drawn from ``--seed``
(``--frames-are-noisy`` when the frames carry their own noise). One 1,800-frame trial takes about 15-25 s
on one core.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from physlearn.errors import InputError

EXIT_BAD_INPUT = 2


def load_frames(path: Path) -> tuple[list[np.ndarray], list | None]:
    """The trials in ``path`` (each (T, 22)) and the setups they were made in, where the input says."""
    from physlearn.data.shards import load_trials
    from physlearn.observer.posterior import check_frames
    from physlearn.userfiles import read_json
    from physlearn.world.trials import parse_specs, replay

    if path.is_dir():
        trials = load_trials(path)
        setups = trials.manifest.get("setups")
        frames = [check_frames(f, f"{path}[{k}]") for k, f in enumerate(trials.frames)]
        return frames, setups
    if not path.exists():
        raise InputError(str(path), "no such file")
    if path.suffix.lower() == ".json":
        specs, _ = parse_specs(read_json(path))
        return replay(specs), [s.setup.to_list() for s in specs]
    if path.suffix.lower() != ".npy":
        raise InputError(str(path), "must be a .npy of frames, a trial-spec .json or a data-set directory")
    try:
        array = np.load(path, allow_pickle=False)
    except (ValueError, OSError, EOFError) as exc:
        raise InputError(str(path), f"is not a readable .npy ({type(exc).__name__})") from None
    if array.ndim == 2:
        array = array[None]
    if array.ndim != 3:
        raise InputError(str(path), f"frames must have shape (N, T, 22) or (T, 22), got {array.shape}")
    if len(array) == 0:
        raise InputError(str(path), "holds no trials (shape (0, T, 22)): nothing to observe")
    return [check_frames(f, f"{path}[{k}]") for k, f in enumerate(array)], None


def load_truth(path: Path, n_trials: int) -> list:
    """A JSON list of setups, one per trial."""
    from physlearn.userfiles import read_json
    from physlearn.world.setups import WorldSetup

    data = read_json(path)
    if not isinstance(data, list):
        raise InputError(str(path), "must hold a JSON list of setups, one per trial")
    if len(data) != n_trials:
        raise InputError(str(path), f"lists {len(data)} setups for {n_trials} trials")
    return [WorldSetup.parse(item, f"{path}[{k}]") for k, item in enumerate(data)]


def _describe(k: int, judgement) -> str:
    from physlearn.observer.hypotheses import FORCE_NAMES, HEAVY_CHOICES, PAIR_NAMES

    forces = " ".join(
        f"{pair} " + "/".join(f"{name[0]}{p:.2f}" for name, p in zip(FORCE_NAMES, row))
        for pair, row in zip(PAIR_NAMES, judgement.force_marginals)
    )
    heavy = " ".join(f"{name}:{p:.2f}" for name, p in zip(HEAVY_CHOICES, judgement.heavy_marginal))
    truth = "" if judgement.p_true is None else f" p(truth) {judgement.p_true:.3g}"
    return (
        f"trial {k}: MAP {judgement.map_setup}{truth} entropy {judgement.entropy:.3f} nats | {forces} | heavy {heavy}"
    )


def _record(judgement, log_post: np.ndarray) -> dict:
    record = {
        "map_setup": judgement.map_setup.to_list(),
        "entropy": judgement.entropy,
        "force_marginals": judgement.force_marginals.tolist(),
        "heavy_marginal": judgement.heavy_marginal.tolist(),
        "log_posterior": log_post.tolist(),
    }
    if judgement.p_true is not None:
        record |= {
            "p_true": judgement.p_true,
            "force_correct": judgement.force_correct.tolist(),
            "mass_correct": judgement.mass_correct,
        }
    return record


#: Frames the observer takes between polls of the stop flag: a trial of 1,800 frames takes 15-25 s, so a signal is
#: answered within about a second.
_STOP_POLL_FRAMES = 60


def _observe_until_stopped(posterior, trial: np.ndarray, stop) -> bool:
    """Feed ``trial`` to ``posterior`` a slice at a time; False if a stop was requested before it was all seen."""
    for start in range(0, len(trial), _STOP_POLL_FRAMES):
        if stop:
            return False
        posterior.observe(trial[start : start + _STOP_POLL_FRAMES])
    return True


def run(args: argparse.Namespace) -> int:
    from physlearn.atomic import atomic_output
    from physlearn.cli.simulate import check_output_path
    from physlearn.observer.config import ObserverConfig
    from physlearn.observer.hypotheses import FORCE_NAMES, HEAVY_CHOICES, PAIR_NAMES, full_space
    from physlearn.observer.posterior import Posterior
    from physlearn.runs import Stopped, graceful_stop
    from physlearn.world.setups import WorldSetup

    if args.out is not None:
        check_output_path(args.out, (".json",))
    config = ObserverConfig(
        segment_frames=args.segment_frames, sigma=args.sigma, perception_noise=not args.frames_are_noisy, seed=args.seed
    )
    config.validate()
    frames, setups = load_frames(args.frames)
    if args.trials is not None:
        frames = frames[: args.trials]
    if args.truth is not None:
        truth = load_truth(args.truth, len(frames))
    elif setups is not None:
        truth = [WorldSetup.parse(s, f"setups[{k}]") for k, s in enumerate(setups[: len(frames)])]
    else:
        truth = None
    for k, trial in enumerate(frames):
        if len(trial) < 2:
            raise InputError(f"{args.frames}[{k}]", f"needs at least 2 frames, got {len(trial)}")
    space = full_space()
    judgements, records = [], []
    with graceful_stop() as stop:
        for k, trial in enumerate(frames):
            posterior = Posterior(ObserverConfig(**{**config.__dict__, "seed": config.seed + k}), space)
            if not _observe_until_stopped(posterior, trial, stop):
                break
            judgement = posterior.judge(truth[k] if truth else None)
            judgements.append(judgement)
            print(_describe(k, judgement), flush=True)
            if args.out is not None:
                records.append(_record(judgement, posterior.log_probabilities()))
    summary = None
    if truth is not None and judgements:
        summary = {
            "trials": len(judgements),
            "force_accuracy": float(np.mean([j.force_correct.mean() for j in judgements])),
            "mass_accuracy": float(np.mean([j.mass_correct for j in judgements])),
            "mean_p_true": float(np.mean([j.p_true for j in judgements])),
            "mean_entropy": float(np.mean([j.entropy for j in judgements])),
        }
    if args.out is not None:
        document = {
            "config": config.__dict__,
            "setups": [s.to_list() for s in space.setups],
            "pairs": list(PAIR_NAMES),
            "force_values": list(FORCE_NAMES),
            "heavy_values": list(HEAVY_CHOICES),
            "trials": records,
            "summary": summary,
            "stopped": bool(stop.requested),
        }
        with atomic_output(args.out) as temp:
            temp.write_text(json.dumps(document, allow_nan=False))
    if summary is not None:
        print(json.dumps(summary, allow_nan=False))
    sys.stdout.flush()
    if stop.requested:
        kept = f"; {args.out} holds them" if args.out is not None else ""
        raise Stopped(f"by {stop.signal_name} after {len(judgements)} of {len(frames)} trials{kept}")
    sys.stdout.flush()
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    from physlearn.cli.numbers import integer_in, number_in, seed
    from physlearn.observer.config import DEFAULT_SEGMENT_FRAMES, DEFAULT_SIGMA, MAX_SIGMA, MIN_SIGMA

    parser = subparsers.add_parser(
        "observe",
        help="the ideal observer's posterior over all setups for each trial",
        description=__doc__.split("\n\n", 1)[1],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("frames", type=Path, help="frames .npy (N, T, 22), trial-spec .json, or data-set directory")
    parser.add_argument("--truth", type=Path, default=None, help="JSON list of setups, one per trial")
    parser.add_argument(
        "--out", type=Path, default=None, help="write every trial's posterior and marginals to this .json"
    )
    parser.add_argument(
        "--sigma",
        type=number_in(MIN_SIGMA, MAX_SIGMA, f"in [{MIN_SIGMA:g}, {MAX_SIGMA:g}] metres"),
        default=DEFAULT_SIGMA,
        help=f"perceptual noise in metres, in [{MIN_SIGMA:g}, {MAX_SIGMA:g}] (default {DEFAULT_SIGMA})",
    )
    parser.add_argument(
        "--segment-frames",
        type=integer_in(1, None, "at least 1"),
        default=DEFAULT_SEGMENT_FRAMES,
        help=f"frames between restarts from the observed state (default {DEFAULT_SEGMENT_FRAMES})",
    )
    parser.add_argument(
        "--seed", type=seed, default=0, help="seed of the perceptual noise (trial k uses seed + k), in [0, 2**32)"
    )
    parser.add_argument(
        "--frames-are-noisy", action="store_true", help="add no perceptual noise: the frames carry their own"
    )
    parser.add_argument(
        "--trials", type=integer_in(1, None, "at least 1"), default=None, help="score only the first N trials"
    )
    parser.set_defaults(handler=run)
