"""evaluate-catch: success rate and mean actions to catch, trained agent against a random agent.

Each of ``episodes`` test episodes is one world (all run batched together) with a random setup
and start state drawn from the random ``seed``; the same worlds are used for both agents. An episode
succeeds if the agent catches a puck within ``max_actions`` actions. *Mean actions* is the mean
number of actions over the successful episodes (as in the dissertation's Table 6.2, where the random
agent's 151.88 with 56% success could not include failed 500-action episodes). The trained
agent acts greedily unless ``epsilon`` is given.
"""

from __future__ import annotations

import json

import numpy as np

from physlearn.agents.random_agent import RandomAgent
from physlearn.agents.rqn import RQNActor
from physlearn.envs.episodes import EpisodeBatch, EpisodeEnd, WorldChooser

#: The dissertation's Table 6.2: (caught, episodes, mean actions) of each agent.
DISSERTATION_TABLE = {"random": (112, 200, 151.88), "trained": (195, 200, 37.92)}


def play_catch_episodes(
    agent, episodes: int, seed=0, max_actions: int = 500, epsilon: float = 0.0, batch: int = 256
) -> list[EpisodeEnd]:
    """Each of ``episodes`` test worlds' one catch episode, played by ``agent`` through the episode engine.

    The worlds' setups and starts are drawn from ``seed`` (an int or a SeedSequence) one episode
    after another, as a rollout worker draws its first episodes; they run ``batch`` at a time.
    Returns one :class:`~physlearn.envs.episodes.EpisodeEnd` per episode, in order.
    """
    setups, starts = WorldChooser().choose_many(np.random.default_rng(seed), episodes)
    ends: list[EpisodeEnd] = []
    for lo in range(0, episodes, batch):
        hi = min(episodes, lo + batch)
        engine = EpisodeBatch(hi - lo, end_on_catch=True, max_actions=max_actions)
        engine.begin(setups[lo:hi], starts[lo:hi])
        found: list[EpisodeEnd] = []
        while engine.live.any():
            found.extend(engine.step(agent.select_action(engine.obs.astype(np.float32), epsilon)).ended)
        ends.extend(EpisodeEnd(lo + e.world, e.actions, e.caught) for e in sorted(found, key=lambda e: e.world))
    return ends


def run_catch_episodes(
    agent, episodes: int, seed=0, max_actions: int = 500, epsilon: float = 0.0, batch: int = 256
) -> dict:
    """Play ``episodes`` catch episodes with ``agent`` (``select_action(states, epsilon)``); their statistics."""
    ends = play_catch_episodes(agent, episodes, seed, max_actions, epsilon, batch)
    caught = np.array([e.caught for e in ends], dtype=bool)
    actions = np.array([e.actions for e in ends], dtype=np.int64)
    n_caught = int(caught.sum())
    return {
        "episodes": episodes,
        "caught": n_caught,
        "success_rate": n_caught / episodes,
        "mean_actions": float(actions[caught].mean()) if n_caught else float("nan"),
    }


def evaluate_catch(
    network_weights: dict | None,
    hidden: int,
    episodes: int = 200,
    seed: int = 0,
    max_actions: int = 500,
    epsilon: float = 0.0,
) -> dict:
    """The trained agent (from ``network_weights``) and a random agent on the same test worlds."""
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
    """Table 6.2's form, with the dissertation's figures beside ours."""
    n = result["episodes"]

    def theirs(agent: str) -> tuple[str, str]:
        caught, episodes, actions = DISSERTATION_TABLE[agent]
        return f"{caught}/{episodes} ({100 * caught / episodes:.1f}%)", f"{actions:.2f}"

    rows = [
        (
            "Random agent",
            f"{result['random_caught']}/{n} ({100 * result['random_success_rate']:.1f}%)",
            f"{result['random_mean_actions']:.2f}",
            *theirs("random"),
        ),
        (
            "Pre-trained agent",
            f"{result['caught']}/{n} ({100 * result['success_rate']:.1f}%)",
            f"{result['mean_actions']:.2f}",
            *theirs("trained"),
        ),
    ]
    head = (
        "",
        f"success rate ({n} test episodes)",
        "average number of actions",
        "dissertation: success",
        "dissertation: actions",
    )
    widths = [max(len(str(r[c])) for r in (head, *rows)) for c in range(len(head))]
    fmt = lambda r: "  ".join(str(v).ljust(w) for v, w in zip(r, widths)).rstrip()  # noqa: E731
    return [fmt(head), "  ".join("-" * w for w in widths), *map(fmt, rows)]


def json_line(result: dict) -> str:
    keys = ("success_rate", "mean_actions", "random_success_rate", "random_mean_actions")
    return json.dumps({k: (None if isinstance(result[k], float) and np.isnan(result[k]) else result[k]) for k in keys})
