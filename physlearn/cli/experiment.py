"""``physlearn experiment compare``: separate, concurrent, random and passive learners on held-out worlds."""

from __future__ import annotations

import sys

from physlearn.cli.options import add_config_options, add_print_config

#: The comparison's defaults: the packaged config of that name (configs/compare.yaml), found from any directory.
COMPARE_CONFIG = "compare"
#: The judgement run's defaults: the packaged verdict run (configs/judge.yaml; configs/judge_small.yaml: minutes).
JUDGE_CONFIG = "judge"


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "experiment", help="experiments that answer the mission's question", description="Experiments."
    )
    sub = parser.add_subparsers(dest="experiment_command", metavar="EXPERIMENT", parser_class=type(parser))
    sub.required = True
    cmp = sub.add_parser(
        "compare",
        help="learning curves of the predictor in held-out worlds for each method; writes runs/<name>/report.md",
        description=(
            "Pre-trains (or reuses) a predictor and a catch agent, runs every method in N held-out worlds x S seeds on "
            "equal frame budgets, and writes report.md (and the same as one page, report.html), plots, curves.jsonl "
            "and a video. Re-running the same command resumes: finished stages and units are kept. Ctrl-C or SIGTERM "
            "stops the whole job (one 'stopped:' line, exit status 0)."
        ),
    )
    add_config_options(
        cmp,
        config_help=f"YAML config (default: the packaged {COMPARE_CONFIG!r}, configs/{COMPARE_CONFIG}.yaml)",
        example="worlds=3",
        default=COMPARE_CONFIG,
    )
    add_print_config(cmp, _compare_config)
    cmp.set_defaults(handler=_compare)
    fig = sub.add_parser(
        "figure-6-3",
        help="dissertation Figure 6.3's protocol (6.4.1) over loops, worlds and seeds; writes runs/<name>/report.md",
        description=(
            "Per world and seed, loops of: the RQN trains against the frozen predictor's loss, it and the random agent "
            "record episodes, a copy of the predictor continues on each recording for many epochs, tested every few. "
            "Writes report.md, summary.json and figure_6_3.png. Re-running resumes; Ctrl-C or SIGTERM stops the job "
            "with one 'stopped:' line and exit status 0."
        ),
    )
    add_config_options(
        fig,
        config_help="YAML config (e.g. figure_6_3, the published protocol); defaults otherwise",
        example="loops=2",
    )
    add_print_config(fig, _figure_6_3_config)
    fig.set_defaults(handler=_figure_6_3)
    jdg = sub.add_parser(
        "judge",
        help="judgement accuracy at people's budget: agents play held-out worlds, a learner reads z; runs/<name>/",
        description=(
            "Each agent plays every held-out world for one trial per seed; the learner (physlearn.inference) and the "
            "ideal observer read the frames at set seconds of world time; writes report.md, judgements.png and "
            "summary.json with paired sign tests (Holm) and strategy shares beside people's (docs/judgements.md). "
            "Re-running resumes; Ctrl-C or SIGTERM stops the job with one 'stopped:' line and exit status 0."
        ),
    )
    add_config_options(
        jdg,
        config_help=f"YAML config (default: the packaged {JUDGE_CONFIG!r}, configs/{JUDGE_CONFIG}.yaml)",
        example="worlds=3",
        default=JUDGE_CONFIG,
    )
    add_print_config(jdg, _judge_config)
    jdg.set_defaults(handler=_judge)


def _compare_config(args):
    from physlearn.config import load_config
    from physlearn.experiments.config import CompareConfig

    return load_config(CompareConfig, args.config, args.overrides)


def _compare(args) -> int:
    return run_comparison(_compare_config(args), args.no_progress, args.overwrite)


def _figure_6_3_config(args):
    from physlearn.config import load_config
    from physlearn.experiments.figure_6_3 import Figure63Config

    return load_config(Figure63Config, args.config, args.overrides)


def _figure_6_3(args) -> int:
    from physlearn.experiments.figure_6_3 import figure_6_3

    return run_stoppable(figure_6_3, _figure_6_3_config(args), args.no_progress, args.overwrite)


def _judge_config(args):
    from physlearn.config import load_config
    from physlearn.judge.config import JudgeConfig

    return load_config(JudgeConfig, args.config, args.overrides)


def _judge(args) -> int:
    from physlearn.judge.config import validate
    from physlearn.judge.run import judge

    config = _judge_config(args)
    validate(config)
    return run_stoppable(judge, config, args.no_progress, args.overwrite)


def run_comparison(config, no_progress: bool, overwrite: bool = False) -> int:
    """The comparison under a signal flag (see :func:`run_stoppable`), its config checked before anything is touched."""
    from physlearn.experiments.comparison import compare
    from physlearn.experiments.config import validate

    validate(config)
    return run_stoppable(compare, config, no_progress, overwrite)


def run_stoppable(job, config, no_progress: bool, overwrite: bool = False) -> int:
    """Run a staged job under a signal flag, holding its run directory's lock; 0 with the report (a stopped stage
    ends the command, see below). ``overwrite`` removes every stage first (:func:`~physlearn.experiments.stages.
    clear_job`); without it a finished stage is kept only if its config is the one asked for."""
    from physlearn.experiments.stages import clear_job
    from physlearn.progress import wanted
    from physlearn.ray_session import in_submitted_job
    from physlearn.runs import RunLock, check_writable_dir, graceful_stop

    if in_submitted_job() and not config.root.is_absolute():
        print(
            f"warning: run directory {config.root} is relative: under ray job submit it lies in the job's working "
            "dir, which Ray deletes with its session; give --set run_dir=/STORAGE/... (README, 'Running on a cluster')",
            file=sys.stderr,
            flush=True,
        )
    check_writable_dir(config.root)
    config.root.mkdir(parents=True, exist_ok=True)
    lock = RunLock(config.root)
    lock.acquire()
    try:
        if overwrite:
            clear_job(config.root)
        # A stopped stage raises JobStopped (a runs.Stopped): physlearn.cli.main prints it and exits EXIT_STOPPED.
        with graceful_stop() as stop:
            report = job(config, progress=wanted(no_progress), stop=stop, log=lambda line: print(line, flush=True))
    finally:
        lock.release()
    print(f"report: {report.resolve()}")  # absolute: under ray job submit the job's working dir is Ray's
    return 0
