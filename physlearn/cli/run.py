"""``physlearn run``: the main job, on the small default of configs/run.yaml that finishes in minutes on 2 cores.

It pre-trains a small predictor (general data that never shows the held-out world) and a catch agent, then continues
the predictor in one held-out world fed by each method of the config's ``methods`` on equal frame budgets, and
writes ``runs/main/``: ``report.md`` with the verdict, table and plots, ``report.html`` (the same report as one
self-contained page, figures and video inside), ``episode.mp4``, ``curves.jsonl`` and TensorBoard logs
(``tensorboard --logdir runs``: groups predictor/, agent/, rollout/, perf/, and the units' hparams). Any key of
``physlearn experiment compare`` can be changed with ``--set``; re-running resumes. Ctrl-C or SIGTERM stops the
whole job (one line, exit status 0, as every long command); re-run to resume.
"""

from __future__ import annotations

from physlearn.cli.options import add_config_options, add_print_config
from physlearn.config import read_yaml
from physlearn.config_files import resolve_config_path

#: The main job's defaults: the packaged config of that name (configs/run.yaml), found from any directory.
RUN_CONFIG = "run"


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "run",
        help=f"the main job: pre-train, learn a held-out world by {', '.join(_default_methods())}, write the report",
        description=__doc__,
    )
    add_config_options(
        parser,
        config_help=f"YAML config (default: the packaged {RUN_CONFIG!r}, configs/{RUN_CONFIG}.yaml)",
        example="active.frames=50000",
        default=RUN_CONFIG,
    )
    add_print_config(parser, _config)
    parser.set_defaults(handler=_run)


def _default_methods() -> list[str]:
    """The methods the main job's packaged config runs (read from it, so the help names what a run does)."""
    return list(read_yaml(resolve_config_path(RUN_CONFIG))["methods"])


def _config(args):
    from physlearn.config import load_config
    from physlearn.experiments.config import CompareConfig

    return load_config(CompareConfig, args.config, args.overrides)


def _run(args) -> int:
    from physlearn.cli.experiment import run_comparison

    config = _config(args)
    status = run_comparison(config, args.no_progress, args.overwrite)
    if status == 0:
        print(f"tensorboard --logdir {config.root}")
    return status
