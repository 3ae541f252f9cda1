"""``physlearn bench NAME``: the speed benchmarks, one module each under :mod:`physlearn.bench`."""

from __future__ import annotations

import importlib
import importlib.util

from physlearn.cli.numbers import integer_in, number_in, seed
from physlearn.cli.options import add_config_options, add_print_config
from physlearn.config_files import resolve_config_path
from physlearn.errors import InputError

#: Bench name -> what it compares.
BENCHES = {
    "sim": "batched simulator (64 worlds, one Space) against one Space per world",
    "predictor": "predictor training at batch 1 against batch 1024",
    "rollout": "rollout workers with batched inference, one against two",
    "concurrent": "the concurrent framework end to end against the dissertation's batch-size-one loop",
    "observer": "the ideal observer's replay over all 3,645 setups batched against one setup at a time",
    "infogain": "training rewarded by the observer's information gain against the concurrent framework",
    "rqn": "the RQN's replay sample and update at the agent's batch size against batch 1",
    "segments": "the perceiving learner's rollout of all 3,645 setups, setups last against batch first",
}


#: A measuring time longer than this is a typo (each bench runs several variants and rounds of it).
MAX_SECONDS = 3600.0
#: A shorter measuring time may time no round at all of a slow variant (1e-9 s divided by zero).
MIN_SECONDS = 0.1


#: A finite measuring time above the floor: 0, negative, NaN or a nanosecond would measure nothing.
_seconds = number_in(MIN_SECONDS, MAX_SECONDS, f"in [{MIN_SECONDS:g}, {MAX_SECONDS:g}] seconds")
_width = integer_in(1, None, "at least 1")


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "bench", help="speed benchmarks (ratios measured side by side)", description="Run a benchmark."
    )
    available = [name for name in BENCHES if importlib.util.find_spec(f"physlearn.bench.{name}") is not None]
    parser.add_argument("name", choices=available, help="; ".join(f"{n}: {BENCHES[n]}" for n in available))
    parser.add_argument(
        "--seconds",
        type=_seconds,
        default=None,
        help=f"measuring time per variant, in [{MIN_SECONDS:g}, {MAX_SECONDS:g}] (default: each bench's own)",
    )
    parser.add_argument("--seed", type=seed, default=0, help="random seed (>= 0)")
    parser.add_argument(
        "--kind",
        default=None,
        help="concurrent: the predictor kind measured (additive, direct, relational; default: the config's "
        "pretrain.kind)",
    )
    parser.add_argument(
        "--width", type=_width, default=None, help="concurrent: the relational predictor's width (default: its own)"
    )
    add_config_options(
        parser,
        config_help="concurrent, rqn: the experiment config whose concurrent unit is measured (default compare)",
        example="active.rqn.replay_ratio=51.2",
        progress=False,
        overwrite=False,
    )
    add_print_config(parser, _experiment_config)
    parser.set_defaults(handler=_run)


def _experiment_config(args):
    """The experiment config bench concurrent and rqn measure a unit of (the others read none)."""
    from physlearn.bench.concurrent import DEFAULT_EXPERIMENT
    from physlearn.config import load_config

    _check_reads_config(args, "--print-config")
    from physlearn.experiments.config import CompareConfig

    return load_config(CompareConfig, args.config or resolve_config_path(DEFAULT_EXPERIMENT), args.overrides)


#: The options only ``bench concurrent`` reads; another bench given one would silently ignore it.
CONCURRENT_ONLY = ("kind", "width")
#: The benches that measure a unit of an experiment config (``--config``, ``--set``); the others read none.
CONFIG_BENCHES = ("concurrent", "rqn")


def _check_reads_config(args, option: str) -> None:
    if args.name not in CONFIG_BENCHES:
        raise InputError(option, f"bench {args.name} reads no config (only {', '.join(CONFIG_BENCHES)} do)")


def _run(args) -> int:
    for option, value in (("--config", args.config), ("--set", args.overrides)):
        if value:
            _check_reads_config(args, option)
    for option in CONCURRENT_ONLY:
        if args.name != "concurrent" and getattr(args, option) is not None:
            raise InputError(f"--{option}", f"is an option of bench concurrent, not of bench {args.name}")
    module = importlib.import_module(f"physlearn.bench.{args.name}")
    return module.run(args)
