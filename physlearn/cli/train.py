"""``physlearn train METHOD``: a pre-trained predictor keeps learning in one new world, fed by a method.

``concurrent`` and ``separate`` are the dissertation's frameworks (5.2, 5.1); ``random`` and
``passive`` are the baselines on the same budget of frames. See :mod:`physlearn.training.active`.
"""

from __future__ import annotations

import json
import sys

from physlearn.cli.options import add_config_options, add_print_config
from physlearn.training.methods import METHODS


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "train", help="active learning in one new world (concurrent, separate, random, passive)", description=__doc__
    )
    parser.add_argument("method", choices=METHODS, help="who feeds the predictor")
    add_config_options(
        parser,
        config_help="YAML config (configs/concurrent.yaml, configs/separate.yaml); defaults otherwise",
        example="frames=100000",
    )
    parser.add_argument("--resume", action="store_true", help="continue from the run directory's latest checkpoint")
    parser.add_argument("--serial", action="store_true", help="run the rollout workers in this process without Ray")
    add_print_config(parser, "physlearn.training.active_config:ActiveConfig")
    parser.set_defaults(handler=_train)


def _train(args) -> int:
    from physlearn.config import load_config
    from physlearn.runs import graceful_stop, prepare_run
    from physlearn.training.active import ActiveConfig, ActiveTrainer

    overrides = [f"method={args.method}"] + list(args.overrides) + (["serial=true"] if args.serial else [])
    config = load_config(ActiveConfig, args.config, overrides)
    run, checkpoint = prepare_run(config, args.resume, overwrite=args.overwrite)
    from physlearn.progress import ProgressBar

    bar = ProgressBar(
        config.frames, config.method, "frame", enabled=not args.no_progress and sys.stderr.isatty(), unit_scale=True
    )
    with graceful_stop() as stop:
        trainer = ActiveTrainer(config, run, resume_from=checkpoint)
        result = trainer.train(
            stop=stop,
            progress=lambda t: bar.show(
                t.progress.frames, test_loss=f"{t.curve['test_loss'][-1]:.4f}", phase=t.progress.phase
            ),
        )
    bar.close()
    run.close()
    result.pop("curve")
    result["checkpoint"] = str(run.checkpoint_dir / "latest.pt")
    print(json.dumps(result), flush=True)
    if result.get("reason") == "stopped":
        from physlearn.runs import stopped_after_checkpoint

        raise stopped_after_checkpoint(stop.signal_name, result["checkpoint"])
    return 0
