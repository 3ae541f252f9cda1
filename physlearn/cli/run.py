"""``physlearn run``: the main job, on a small built-in default that finishes in minutes on 2 cores.

It pre-trains a small predictor (general data that never shows the held-out world) and a catch
agent, then continues the predictor in one held-out world fed by the concurrent framework, a
random agent and passive observation on equal frame budgets, and writes ``runs/main/``:
``report.md`` with the table and plots, ``episode.mp4``, ``curves.jsonl`` and TensorBoard logs
(``tensorboard --logdir runs``: groups predictor/, agent/, rollout/, perf/). Any key of
``physlearn experiment compare`` can be changed with ``--set``; re-running resumes.
"""

from __future__ import annotations

from physlearn.cli.options import add_overrides


#: The built-in default: the comparison, scaled to one world, one seed and a few minutes.
MAIN_DEFAULTS = (
    "name=main",
    "worlds=1",
    "seeds=1",
    "methods=[concurrent, random, passive]",
    "parallel_units=1",
    "video_actions=240",
    "pretrain.train_trials=100",
    "pretrain.test_trials=20",
    "pretrain.hidden=128",
    "pretrain.lr=1e-3",
    "pretrain.batch_size=256",
    "pretrain.epochs=6",
    "pretrain.epoch_samples=100000",
    "pretrain.catch_minutes=3.0",
    "active.frames=150000",
    "active.eval_every=15000",
    "active.test_trials=10",
    "active.predictor.lr=3e-4",
    "active.predictor.batch_size=256",
)


def register(subparsers) -> None:
    parser = subparsers.add_parser("run", help="the main job: pre-train, learn a held-out world three ways, write the report", description=__doc__)
    add_overrides(parser, "active.frames=50000")
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")
    parser.set_defaults(handler=_run)


def _run(args) -> int:
    from physlearn.config import load_config
    from physlearn.experiments.compare import CompareConfig, compare
    from physlearn.runs import graceful_stop

    config = load_config(CompareConfig, None, list(MAIN_DEFAULTS) + list(args.overrides))
    with graceful_stop() as stop:
        report = compare(config, progress=not args.no_progress, stop=stop)
    print(f"report: {report}")
    print(f"tensorboard --logdir {config.root}")
    return 0
