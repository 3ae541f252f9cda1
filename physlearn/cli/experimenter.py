"""``physlearn experimenter``: an RQN trained across worlds to experiment (docs/experimenter.md)."""

from __future__ import annotations

import json
import sys

from physlearn.cli.options import add_config_options, add_overrides, add_print_config


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "experimenter",
        help="an agent that learns, across worlds, to experiment on the hidden properties",
        description="The experimenter: an RQN rewarded by what its frames teach the frozen learner about z.",
    )
    sub = parser.add_subparsers(dest="experimenter_command", metavar="ACTION", parser_class=type(parser))
    sub.required = True
    train = sub.add_parser(
        "train",
        help="train the experimenter: each episode a new random world, z inferred online from the prior",
        description="Train the experimenter (one process, no Ray); ends with the trained agent, random and passive "
        "play on held-out worlds (summary.json in the run directory).",
    )
    add_config_options(
        train,
        config_help="YAML config (e.g. configs/experimenter.yaml); defaults otherwise",
        example="reward.kind=gamma_progress",
    )
    add_print_config(train, _config)
    train.set_defaults(handler=_train)
    evaluate = sub.add_parser(
        "evaluate",
        help="the trained experimenter, random and passive play on held-out worlds (the training run's evaluation)",
        description="Play a checkpoint's experimenter, random and passive on the same held-out worlds; print JSON.",
    )
    evaluate.add_argument("checkpoint", help="checkpoint .pt of physlearn experimenter train")
    add_overrides(evaluate, example="eval_worlds=32")
    evaluate.set_defaults(handler=_evaluate)


def _config(args):
    from physlearn.config import load_config
    from physlearn.experimenter.config import ExperimenterConfig

    return load_config(ExperimenterConfig, args.config, list(args.overrides))


def _train(args) -> int:
    from physlearn.experimenter.train import ExperimenterTrainer
    from physlearn.progress import ProgressBar
    from physlearn.runs import Stopped, graceful_stop, prepare_run

    config = _config(args)
    run, _ = prepare_run(config, resume=False, overwrite=args.overwrite)
    bar = ProgressBar(config.episodes, "experimenter", "ep", enabled=not args.no_progress and sys.stderr.isatty())
    with graceful_stop() as stop:
        trainer = ExperimenterTrainer(config, run)
        result = trainer.train(
            stop=stop,
            progress=lambda t, m: bar.show(
                t.episodes,
                reward=f"{m['experimenter/reward_per_episode']:.3f}",
                eps=f"{m['experimenter/epsilon']:.2f}",
            ),
        )
    bar.close()
    run.close()
    result["evaluation"] = _means(result.pop("evaluation", {}))
    print(json.dumps(result), flush=True)
    if result["reason"] == "stopped":  # no --resume here (replay is not saved): the checkpoint is the agent so far
        by = f"by {stop.signal_name}" if stop.signal_name else "on a signal"
        raise Stopped(f"{by}; checkpoint {result['checkpoint']} saved (no evaluation; the run cannot be resumed)")
    return 0


def _means(evaluation: dict) -> dict:
    """Each agent's means and curve (the per-world lists stay in summary.json)."""
    return {
        agent: {k: v for k, v in scores.items() if k != "per_world"}
        for agent, scores in evaluation.items()
        if isinstance(scores, dict)
    }


def _evaluate(args) -> int:
    import tempfile
    from pathlib import Path

    from physlearn.config import load_config
    from physlearn.experimenter.config import ExperimenterConfig
    from physlearn.experimenter.play import check_held_out, evaluate_held_out
    from physlearn.experimenter.policy import load_policy
    from physlearn.runs import load_checkpoint, stop_at_once

    policy = load_policy(args.checkpoint)
    _, meta = load_checkpoint(args.checkpoint)
    with tempfile.TemporaryDirectory() as folder:  # the run's config (JSON is YAML), then --set on top
        saved = Path(folder) / "config.yaml"
        saved.write_text(json.dumps(meta["config"]))
        config = load_config(ExperimenterConfig, saved, list(args.overrides))
    check_held_out(meta, config, str(args.checkpoint))
    with stop_at_once():
        evaluation = evaluate_held_out(config, policy, policy.learner)
    print(json.dumps({"checkpoint": str(args.checkpoint), "evaluation": _means(evaluation)}), flush=True)
    return 0
