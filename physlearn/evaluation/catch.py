"""evaluate-catch: success rate and mean actions to catch, trained agent against a random agent.

Each of ``episodes`` test episodes is one world (all run batched together) with a random setup
and start state drawn from ``seed``; the same worlds are used for both agents. An episode
succeeds if the agent catches a puck within ``max_actions`` actions. *Mean actions* is the mean
number of actions over the successful episodes (as in the seed's Table 6.2, where the random
agent's 151.88 with 56% success could not include failed 500-action episodes). The trained
agent acts greedily unless ``epsilon`` is given.
"""

from __future__ import annotations

import json

import numpy as np

from physlearn.envs.rewards import catch_happened
from physlearn.world.setups import random_setup
from physlearn.world.simulator import BatchedWorlds
from physlearn.world.start_states import sample_start

SEED_TABLE = {"random": (112, 200, 151.88), "trained": (195, 200, 37.92)}


def run_catch_episodes(agent, episodes: int, seed: int = 0, max_actions: int = 500, epsilon: float = 0.0, batch: int = 256) -> dict:
    """Play ``episodes`` catch episodes with ``agent`` (``select_action(states, epsilon)``)."""
    rng = np.random.default_rng(seed)
    setups = [random_setup(rng) for _ in range(episodes)]
    starts = [sample_start(rng) for _ in range(episodes)]
    actions_taken = np.zeros(episodes, dtype=np.int64)
    caught = np.zeros(episodes, dtype=bool)
    for lo in range(0, episodes, batch):
        hi = min(episodes, lo + batch)
        m = hi - lo
        worlds = BatchedWorlds(m)
        worlds.reset_worlds(np.arange(m), setups[lo:hi], starts[lo:hi])
        obs = worlds.run_opening()
        live = np.ones(m, dtype=bool)
        for t in range(max_actions):
            act = agent.select_action(obs.astype(np.float32), epsilon)
            nxt = worlds.step_action(act)
            got = catch_happened(obs[:, -1], nxt[:, -1]) & live
            actions_taken[lo:hi][live] += 1
            caught[lo:hi] |= got
            live &= ~got
            obs = nxt
            if not live.any():
                break
    n_caught = int(caught.sum())
    return {
        "episodes": episodes,
        "caught": n_caught,
        "success_rate": n_caught / episodes,
        "mean_actions": float(actions_taken[caught].mean()) if n_caught else float("nan"),
    }


def evaluate_catch(network_weights: dict | None, hidden: int, episodes: int = 200, seed: int = 0, max_actions: int = 500, epsilon: float = 0.0) -> dict:
    """The trained agent (from ``network_weights``) and a random agent on the same test worlds."""
    from physlearn.agents.random_agent import RandomAgent
    from physlearn.agents.rqn import RQNActor

    actor = RQNActor(hidden, seed=seed)
    if network_weights is not None:
        actor.network.load_state_dict(network_weights)
    trained = run_catch_episodes(actor, episodes, seed, max_actions, epsilon)
    rand = run_catch_episodes(RandomAgent(seed), episodes, seed, max_actions)
    return {
        "success_rate": trained["success_rate"],
        "mean_actions": trained["mean_actions"],
        "random_success_rate": rand["success_rate"],
        "random_mean_actions": rand["mean_actions"],
        "caught": trained["caught"],
        "random_caught": rand["caught"],
        "episodes": episodes,
    }


def table_lines(result: dict) -> list[str]:
    """Table 6.2's form, with the seed's figures beside ours."""
    n = result["episodes"]
    rows = [
        ("Random agent", f"{result['random_caught']}/{n} ({100 * result['random_success_rate']:.1f}%)", f"{result['random_mean_actions']:.2f}", "112/200 (56.0%)", "151.88"),
        ("Pre-trained agent", f"{result['caught']}/{n} ({100 * result['success_rate']:.1f}%)", f"{result['mean_actions']:.2f}", "195/200 (97.5%)", "37.92"),
    ]
    head = ("", f"success rate ({n} test episodes)", "average number of actions", "seed: success", "seed: actions")
    widths = [max(len(str(r[c])) for r in (head, *rows)) for c in range(len(head))]
    fmt = lambda r: "  ".join(str(v).ljust(w) for v, w in zip(r, widths)).rstrip()  # noqa: E731
    return [fmt(head), "  ".join("-" * w for w in widths), *map(fmt, rows)]


def json_line(result: dict) -> str:
    keys = ("success_rate", "mean_actions", "random_success_rate", "random_mean_actions")
    return json.dumps({k: (None if isinstance(result[k], float) and np.isnan(result[k]) else result[k]) for k in keys})
