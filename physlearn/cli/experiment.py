"""``physlearn experiment compare``: separate, concurrent, random and passive learners on held-out worlds."""

from __future__ import annotations

from physlearn.cli.options import add_config_options


def register(subparsers) -> None:
    parser = subparsers.add_parser("experiment", help="experiments that answer the mission's question", description="Experiments.")
    sub = parser.add_subparsers(dest="experiment_command", metavar="EXPERIMENT", parser_class=type(parser))
    sub.required = True
    cmp = sub.add_parser(
        "compare",
        help="learning curves of the predictor in held-out worlds for each method; writes runs/<name>/report.md",
        description="Pre-trains (or reuses) a predictor and a catch agent, runs every method in N held-out worlds x S seeds on equal frame budgets, and writes report.md, plots, curves.jsonl and a video. Re-running the same command resumes: finished stages and units are kept.",
    )
    add_config_options(cmp, config_help="YAML config (configs/compare.yaml); defaults otherwise", example="worlds=3")
    cmp.add_argument("--print-config", action="store_true", help="list the config keys and exit")
    cmp.set_defaults(handler=_compare)


def _compare(args) -> int:
    import sys

    from physlearn.config import describe, load_config
    from physlearn.experiments.compare import CompareConfig, compare
    from physlearn.runs import graceful_stop

    if args.print_config:
        print("\n".join(describe(CompareConfig)))
        return 0
    config = load_config(CompareConfig, args.config, args.overrides)
    with graceful_stop() as stop:
        report = compare(config, progress=not args.no_progress and sys.stderr.isatty(), stop=stop)
    print(f"report: {report}")
    return 0
