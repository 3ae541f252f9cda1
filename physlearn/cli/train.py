"""``physlearn train METHOD``: a pre-trained predictor keeps learning in one new world, fed by a method.

Every method feeds the predictor the same budget of frames; the methods are the rows of the method table
(:data:`physlearn.methods.METHOD_SPECS`), listed at the end of ``physlearn train --help``. See
:mod:`physlearn.training.active`.
"""

from __future__ import annotations

import argparse
import json
import sys
import textwrap

from physlearn.cli.options import add_config_options, add_print_config
from physlearn.methods import METHOD_SPECS, METHODS


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "train",
        help=f"active learning in one new world ({', '.join(METHODS)})",
        description=__doc__,
        epilog="methods:\n" + "\n".join(f"  {name}: {METHOD_SPECS[name].doc}" for name in METHODS),
        formatter_class=_MethodsEpilog,
    )
    parser.add_argument("method", choices=METHODS, help="who feeds the predictor (see methods below)")
    add_config_options(
        parser,
        config_help="YAML config (configs/concurrent.yaml, configs/separate.yaml); defaults otherwise",
        example="frames=100000",
    )
    parser.add_argument("--resume", action="store_true", help="continue from the run directory's latest checkpoint")
    parser.add_argument("--serial", action="store_true", help="run the rollout workers in this process without Ray")
    add_print_config(parser, _config)
    parser.set_defaults(handler=_train)


class _MethodsEpilog(argparse.HelpFormatter):
    """The epilog keeps its lines (one method a line); the description is wrapped as usual."""

    def _fill_text(self, text: str, width: int, indent: str) -> str:
        if text.startswith("methods:"):
            return "\n".join(
                textwrap.fill(line, width, initial_indent=indent, subsequent_indent=indent + "    ")
                for line in text.splitlines()
            )
        return super()._fill_text(text, width, indent)


def _config(args):
    from physlearn.config import load_config
    from physlearn.training.active_config import ActiveConfig

    overrides = [f"method={args.method}"] + list(args.overrides) + (["loop.serial=true"] if args.serial else [])
    return load_config(ActiveConfig, args.config, overrides)


def _train(args) -> int:
    from physlearn.runs import graceful_stop, prepare_run
    from physlearn.training.active import ActiveTrainer

    config = _config(args)
    run, checkpoint = prepare_run(config, args.resume, overwrite=args.overwrite)
    from physlearn.progress import ProgressBar

    bar = ProgressBar(
        config.frames, config.method, "frame", enabled=not args.no_progress and sys.stderr.isatty(), unit_scale=True
    )
    with graceful_stop() as stop:
        trainer = ActiveTrainer.from_config(config, run, resume_from=checkpoint)
        result = trainer.train(
            stop=stop,
            progress=lambda t: bar.show(
                t.progress.frames, test_loss=f"{t.curve['test_loss'][-1]:.4f}", phase=t.progress.phase
            ),
        )
    bar.close()
    run.close()
    line = result.to_dict()
    line.pop("curve")
    line["checkpoint"] = str(run.checkpoint_dir / "latest.pt")
    print(json.dumps(line), flush=True)
    if result.reason == "stopped":
        from physlearn.runs import stopped_after_checkpoint

        raise stopped_after_checkpoint(stop.signal_name, line["checkpoint"])
    return 0
