"""``physlearn predictor``: pre-train the world predictor and evaluate checkpoints against baselines."""

from __future__ import annotations

import json
from pathlib import Path

from physlearn.cli.options import add_config_keys_to_help, add_config_options, add_print_config

#: Open-loop rollouts are held in memory at once (about 23 KB each with the 60-frame horizon): more than this
#: would need gigabytes, so it is refused up front rather than ending in MemoryError.
MAX_ROLLOUTS = 65536


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "predictor", help="world predictor: pretrain, evaluate", description="The world predictor."
    )
    sub = parser.add_subparsers(dest="predictor_command", metavar="ACTION", parser_class=type(parser))
    sub.required = True

    pre = sub.add_parser(
        "pretrain",
        help="pre-train on a trial set",
        description="Pre-train the world predictor (checkpoints, TensorBoard, progress bar).",
    )
    add_config_options(
        pre,
        config_help="pretrain config YAML (default configs/predictor.yaml)",
        example="lr=1.0e-5 --set model.kind=direct",
        default="configs/predictor.yaml",
    )
    pre.add_argument("--resume", action="store_true", help="continue from the run directory's latest checkpoint")
    add_print_config(pre, _pretrain_config)
    pre.set_defaults(handler=_pretrain)
    add_config_keys_to_help(pre, "physlearn.training.pretrain_predictor:PretrainConfig")

    ev = sub.add_parser(
        "evaluate",
        help="test losses (Table 6.1 form) and rollout errors",
        description="Score checkpoints and the baselines on a test set.",
    )
    ev.add_argument("checkpoints", nargs="+", metavar="CKPT", help="predictor checkpoints (.pt)")
    ev.add_argument("--data", required=True, help="test set directory")
    ev.add_argument("--samples", type=int, default=0, help="test windows to score (default 0: all)")
    ev.add_argument("--rollouts", type=int, default=512, help="open-loop rollouts per model (default 512)")
    ev.add_argument("--seed", type=int, default=0, help="seed of the sampled windows and the random baseline")
    ev.add_argument("--threads", type=int, default=2, help="torch threads (default 2)")
    ev.add_argument("--json", metavar="PATH", help="also write the figures as JSON to PATH")
    ev.set_defaults(handler=_evaluate)

    from physlearn.cli import identify

    identify.register(sub)


def _pretrain_config(args):
    from physlearn.config import load_config
    from physlearn.training.pretrain_predictor import PretrainConfig

    return load_config(PretrainConfig, args.config, args.overrides)


def _pretrain(args) -> int:
    from physlearn.progress import wanted
    from physlearn.training.pretrain_predictor import pretrain

    config = _pretrain_config(args)
    result = pretrain(config, resume=args.resume, progress=wanted(args.no_progress), overwrite=args.overwrite)
    state = "stopped early" if result["stopped"] else "done"
    print(
        f"{state}: {result['epochs']} epochs, {result['steps']} steps, test loss {result['test_loss']:.4f}, checkpoint "
        f"{result['checkpoint']}",
        flush=True,
    )
    if result["stopped"]:
        from physlearn.runs import stopped_after_checkpoint

        raise stopped_after_checkpoint(None, result["checkpoint"])
    return 0


def _evaluate(args) -> int:
    import torch

    from physlearn.cli.simulate import check_output_path
    from physlearn.config import MAX_THREADS
    from physlearn.data.shards import load_trials
    from physlearn.data.windows import INPUT_FRAMES
    from physlearn.errors import InputError
    from physlearn.evaluation.predictor_table import (
        HORIZONS,
        compute_test_losses,
        difference_table,
        load_predictor,
        rollout_errors,
        rollout_table,
        table_6_1,
    )

    if args.samples < 0 or args.rollouts < 1 or args.threads < 1:
        raise InputError("--samples/--rollouts/--threads", "samples must be >= 0, rollouts and threads >= 1")
    if args.rollouts > MAX_ROLLOUTS:
        raise InputError("--rollouts", f"{args.rollouts} rollouts would not fit in memory (at most {MAX_ROLLOUTS})")
    if args.threads > MAX_THREADS:
        raise InputError("--threads", f"{args.threads} is above the maximum {MAX_THREADS}")
    if args.seed < 0:
        raise InputError("--seed", f"must be >= 0, got {args.seed}")
    if args.json:
        check_output_path(Path(args.json), None, "--json")  # before the evaluation, not after it
    torch.set_num_threads(args.threads)
    predictors = [load_predictor(path) for path in args.checkpoints]
    trials = load_trials(args.data)
    needed = INPUT_FRAMES + max(HORIZONS)
    if trials.n_frames < needed:
        raise InputError(
            args.data,
            f"trials of {trials.n_frames} frames are too short: evaluation needs {needed} ({INPUT_FRAMES} inputs + "
            f"{max(HORIZONS)}-frame rollouts)",
        )
    losses = compute_test_losses(predictors, trials, samples=args.samples, seed=args.seed)
    print(f"Test losses on {args.data} ({trials.n_trials} trials)")
    print("\n".join(table_6_1(predictors, losses)))
    reference = predictors[0].weights
    if any(not torch.allclose(p.weights, reference) for p in predictors):
        print("note: the checkpoints carry different loss weights; baselines use the first checkpoint's")
    rollouts = rollout_errors(predictors, trials, starts=args.rollouts, seed=args.seed)
    errors = rollouts.means
    differences = rollouts.minus("constant_velocity", [p.path for p in predictors])
    print()
    print(f"Open-loop rollout: mean puck position error (m) after 1, 5, 30, 60 frames, {args.rollouts} rollouts")
    print("\n".join(rollout_table(predictors, errors)))
    print()
    print(
        "Rollout error minus constant velocity's from the same starts (mm), mean [95% interval over the "
        f"{rollouts.n_trials} test trials the starts lie in]"
    )
    print("\n".join(difference_table(predictors, differences)))
    if args.json:
        from physlearn.atomic import write_text

        figures = {
            "test_loss": losses,
            "rollout_error_m": errors,
            "rollout_minus_constant_velocity_m": differences,
            "checkpoints": {
                p.path: {"kind": p.model.config.kind, "lr": p.meta.get("lr"), "epoch": p.meta.get("epoch")}
                for p in predictors
            },
        }
        write_text(args.json, json.dumps(figures, indent=1))
    return 0
