"""Settings lists the tests share, so that one tiny run is spelt once: ``key=value`` overrides, what a config file's
``--set`` and :func:`physlearn.config.load_config` take (:func:`set_args` turns a list into command-line words).

Each list fixes only what makes its run small; a test adds what it is about (its run directory, its budget, its
method) after it, where a later override wins.
"""

from __future__ import annotations

from collections.abc import Iterable

#: A `physlearn train` run small enough to start in a subprocess and stop with a signal: a hidden size of 8, one
#: chunk of 8 worlds x 4 actions at a time, a test set of one trial scored on 200 windows every 2,000 frames. The
#: test sets the frame budget (the stopped runs a large one, so only the signal ends them).
TINY_TRAIN = [
    "agent.hidden=8",
    "rollout.worlds_per_worker=8",
    "rollout.chunk_actions=4",
    "test_trials=1",
    "test_samples=200",
    "eval_every=2000",
    "predictor.batch_size=128",
]

#: A cross-play stage small enough for a test: each unit's final policy plays 2 trials of 100 frames, 200 windows of
#: a world's column are scored.
TINY_CROSS_PLAY = ["cross_play.trials=2", "cross_play.frames_per_trial=100", "cross_play.samples=200"]

#: The active-learning settings of an `experiment compare` unit small enough for a test: 600 frames, evaluated
#: every 300 on 200 windows of one test trial, chunks of 4 worlds x 4 actions; and a tiny cross-play stage.
TINY_UNIT = [
    *TINY_CROSS_PLAY,
    "active.frames=600",
    "active.eval_every=300",
    "active.test_trials=1",
    "active.test_samples=200",
    "active.rollout.worlds_per_worker=4",
    "active.rollout.chunk_actions=4",
]

#: An in-process active-learning run (an :class:`~physlearn.training.active.ActiveConfig`) at a tiny scale: serial,
#: a hidden size of 6, chunks of 8 worlds x 8 actions, 200 test windows of one trial, no time-based checkpoints.
#: The RQN's replay ratio and target period stay the defaults'.
TINY_ACTIVE = [
    "serial=true",
    "agent.hidden=6",
    "test_trials=1",
    "test_samples=200",
    "rollout.worlds_per_worker=8",
    "rollout.chunk_actions=8",
    "predictor.batch_size=256",
    "checkpoint_every_s=0",
]


def set_args(overrides: Iterable[str]) -> list[str]:
    """The command-line words for ``overrides``: ``--set`` before each one."""
    return [word for override in overrides for word in ("--set", override)]
