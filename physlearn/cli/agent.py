"""``physlearn agent``: catch pre-training of the RQN agent and its evaluation (Table 6.2)."""

from __future__ import annotations

import json
import sys

from physlearn.cli.numbers import integer_in, number_in, seed
from physlearn.cli.options import add_config_options, add_print_config

#: Test episodes of evaluate-catch: they run 256 at a time, so this bounds a run to hours, not for ever.
MAX_EPISODES = 100_000
#: Actions before a test episode fails (the dissertation's 500; a puck is caught in about 40).
MAX_EPISODE_ACTIONS = 100_000


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "agent", help="RQN agent: catch pre-training and evaluation", description="The RQN agent."
    )
    sub = parser.add_subparsers(dest="agent_command", metavar="ACTION", parser_class=type(parser))
    sub.required = True

    pre = sub.add_parser(
        "pretrain-catch",
        help="pre-train the agent to catch pucks (reward catch + approach)",
        description="Catch pre-training (dissertation 6.3) with rollout workers on Ray, or --serial.",
    )
    add_config_options(
        pre, config_help="YAML config (e.g. configs/catch.yaml); defaults otherwise", example="rollout.workers=2"
    )
    pre.add_argument("--resume", action="store_true", help="continue from the run directory's latest checkpoint")
    pre.add_argument("--serial", action="store_true", help="run workers in this process without Ray")
    add_print_config(pre, _catch_config)
    pre.set_defaults(handler=_pretrain)

    ev = sub.add_parser(
        "evaluate-catch",
        help="success rate and actions to catch, agent vs random (Table 6.2)",
        description="Evaluate a catch checkpoint against a random agent on the same test worlds.",
    )
    ev.add_argument(
        "checkpoint", help="checkpoint .pt written by pretrain-catch (e.g. runs/catch/checkpoints/latest.pt)"
    )
    ev.add_argument(
        "--episodes",
        type=integer_in(1, MAX_EPISODES + 1, f"in [1, {MAX_EPISODES}]"),
        default=200,
        help=f"test episodes, at most {MAX_EPISODES} (default 200)",
    )
    ev.add_argument("--seed", type=seed, default=12345, help="random seed of the test worlds, in [0, 2**32)")
    ev.add_argument(
        "--max-actions",
        type=integer_in(1, MAX_EPISODE_ACTIONS + 1, f"in [1, {MAX_EPISODE_ACTIONS}]"),
        default=500,
        help="actions before an episode fails (default 500)",
    )
    ev.add_argument(
        "--epsilon",
        type=number_in(0.0, 1.0, "in [0, 1]"),
        default=0.0,
        help="exploration while testing (default 0: greedy)",
    )
    ev.add_argument("--hidden", type=int, default=None, help="expected hidden size (default: the checkpoint's config)")
    ev.set_defaults(handler=_evaluate)


def _catch_config(args):
    from physlearn.training.catch import load_catch_config

    return load_catch_config(args.config, list(args.overrides) + (["serial=true"] if args.serial else []))


def _pretrain(args) -> int:
    from physlearn.runs import prepare_run
    from physlearn.training.catch import CatchTrainer

    config = _catch_config(args)
    run, checkpoint = prepare_run(config, args.resume, overwrite=args.overwrite)
    from physlearn.progress import ProgressBar
    from physlearn.runs import graceful_stop

    bar = ProgressBar(
        config.total_actions, "catch", "act", enabled=not args.no_progress and sys.stderr.isatty(), unit_scale=True
    )
    with graceful_stop() as stop:
        trainer = CatchTrainer(config, run, resume_from=checkpoint)
        result = trainer.train(
            stop=stop, progress=lambda t: bar.show(t.counters.actions, eps=f"{t.epsilon():.3f}", upd=t.counters.updates)
        )
    bar.close()
    run.close()
    result["checkpoint"] = str(run.checkpoint_dir / "latest.pt")
    print(json.dumps(result), flush=True)
    if result.get("reason") == "stopped":
        from physlearn.runs import stopped_after_checkpoint

        raise stopped_after_checkpoint(stop.signal_name, result["checkpoint"])
    return 0


def _evaluate(args) -> int:
    from physlearn.agents.rqn import check_shape, shape_of
    from physlearn.errors import InputError
    from physlearn.evaluation.catch import evaluate_catch, json_line, table_lines
    from physlearn.runs import load_checkpoint, stop_at_once

    tensors, meta = load_checkpoint(args.checkpoint)
    weights = tensors.get("network")
    if not isinstance(weights, dict) or "head.weight" not in weights:
        raise InputError(args.checkpoint, "is not a catch-agent checkpoint (no RQN network)")
    check_shape(weights, args.hidden if args.hidden is not None else meta.get("hidden"), args.checkpoint)
    hidden = shape_of(weights)["hidden"]
    try:
        with stop_at_once():  # nothing to save: the table needs every episode
            result = evaluate_catch(weights, hidden, args.episodes, args.seed, args.max_actions, args.epsilon)
    except RuntimeError as exc:  # load_state_dict: shapes or keys do not match the RQN
        raise InputError(args.checkpoint, f"does not match the RQN network: {str(exc).splitlines()[0]}") from None
    print("\n".join(table_lines(result)))
    print(json_line(result))
    return 0
