"""``physlearn predictor identify``: identification regret and judgement accuracy against frames of a world seen.

A conditioned checkpoint, a test set whose manifest lists each trial's setup; every method of
:mod:`physlearn.inference` named in ``--methods`` follows each trial (``gradient+network`` is gradient inference
with ``adapt: world+network``). Writes ``identification.json`` (per trial, the summary, people's lines and the
world-specific headroom) and ``judgements.png`` into ``--out`` (docs/conditioned.md).
"""

from __future__ import annotations

import json
from pathlib import Path

from physlearn.cli.options import add_overrides

#: The methods ``--methods`` may name, each an inference method and how the network takes part.
METHOD_CHOICES = {
    "gradient": ("gradient", "world"),
    "gradient+network": ("gradient", "world+network"),
    "observer": ("observer", "world"),
    "segments": ("segments", "world"),
    "ideal": ("ideal", "world"),
}


def register(sub) -> None:
    parser = sub.add_parser(
        "identify",
        help="identification regret and judgement accuracy against frames seen (conditioned models)",
        description="Infer each held-out trial's world online and score it at 30 ... 1,800 frames.",
    )
    parser.add_argument("checkpoint", metavar="CKPT", help="a conditioned predictor checkpoint (.pt)")
    parser.add_argument("--data", required=True, help="test set directory (its manifest lists the setups)")
    parser.add_argument("--out", required=True, help="output folder (created; identification.json, judgements.png)")
    parser.add_argument("--trials", type=int, default=10, help="held-out trials to score (default 10)")
    parser.add_argument(
        "--methods",
        default="gradient,observer,ideal",
        help=f"comma-separated, of {', '.join(METHOD_CHOICES)} (default gradient,observer,ideal)",
    )
    parser.add_argument("--frames", default="30,60,120,240,600,1800", help="checkpoints in frames (comma-separated)")
    parser.add_argument("--windows", type=int, default=1000, help="windows per trial the regret is scored on")
    parser.add_argument(
        "--headroom-windows", type=int, default=200, help="windows per trial for the headroom (0: none)"
    )
    parser.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    add_overrides(parser, "gradient.lr=0.1 --set observer.stride=10 (physlearn.inference.config:InferenceConfig)")
    parser.set_defaults(handler=_identify)


def _ints(text: str, option: str) -> list[int]:
    from physlearn.errors import InputError

    try:
        values = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise InputError(option, f"must be comma-separated whole numbers, got {text!r}") from None
    if not values or min(values) < 1:
        raise InputError(option, f"must list positive frame counts, got {text!r}")
    return sorted(set(values))


def _identify(args) -> int:
    import torch

    from physlearn.config import MAX_THREADS, load_config
    from physlearn.data.shards import load_trials
    from physlearn.errors import InputError
    from physlearn.evaluation.identification import identify, plot_judgements
    from physlearn.evaluation.predictor_table import load_predictor
    from physlearn.inference.config import InferenceConfig
    from physlearn.inference.factory import build_inference
    from physlearn.models.oracle import trial_setups

    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    unknown = [m for m in methods if m not in METHOD_CHOICES]
    if unknown or not methods:
        raise InputError("--methods", f"{', '.join(unknown) or 'none'}: choose from {', '.join(METHOD_CHOICES)}")
    frames = _ints(args.frames, "--frames")
    if args.trials < 1 or args.windows < 1 or args.headroom_windows < 0:
        raise InputError("--trials/--windows/--headroom-windows", "trials and windows must be >= 1, headroom >= 0")
    if not 1 <= args.threads <= MAX_THREADS:
        raise InputError("--threads", f"must be 1 to {MAX_THREADS}, got {args.threads}")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise InputError("--out", f"{str(out)!r} is a file")
    base = load_config(InferenceConfig, None, args.overrides)
    predictor = load_predictor(args.checkpoint)
    if not getattr(predictor.model, "conditioned", False):
        raise InputError(args.checkpoint, "is not a conditioned predictor (model.relational.conditioned)")
    trials = load_trials(args.data)
    if trial_setups(trials) is None:
        raise InputError(args.data, "the manifest lists no per-trial setups")
    torch.set_num_threads(args.threads)
    inferences = {}
    for name in methods:
        base.method, base.adapt = METHOD_CHOICES[name]
        inferences[name] = build_inference(base, predictor.model, predictor.weights)
    result = identify(
        trials,
        inferences,
        predictor.model,
        predictor.weights,
        args.trials,
        frames,
        args.windows,
        args.headroom_windows,
        on_trial=lambda k: print(f"trial {k} done", flush=True),
    )
    result["checkpoint"] = args.checkpoint
    result["data"] = args.data
    out.mkdir(parents=True, exist_ok=True)
    (out / "identification.json").write_text(json.dumps(result, indent=1) + "\n")
    plot_judgements(result, out / "judgements.png")
    for name, summary in result["summary"].items():
        row = ", ".join(
            f"{f}: {v['mean']:.2f}/{summary['mass_accuracy'][f]['mean']:.2f}"
            for f, v in summary["force_accuracy"].items()
        )
        print(f"{name}: force/mass accuracy by frames {row}")
    if "headroom_world_specific" in result:
        print(f"world-specific headroom (prior mixture minus oracle): {result['headroom_world_specific']:.5f}")
    print(f"wrote {out / 'identification.json'} and {out / 'judgements.png'}")
    return 0
