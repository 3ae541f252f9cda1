"""The random interactor really grabs, drags, throws and lets go; passive worlds do nothing."""

import numpy as np

from physlearn.data.interactor import RandomInteractor, steer
from physlearn.world.cursor import Action
from physlearn.world.setups import random_setup
from physlearn.world.simulator import BatchedWorlds
from physlearn.world.start_states import sample_start


def _run(n_actions=200, m=8, active=None, seed=0):
    rng = np.random.default_rng(seed)
    worlds = BatchedWorlds(m)
    worlds.reset_worlds(
        np.arange(m), [random_setup(rng, with_forces=False) for _ in range(m)], [sample_start(rng) for _ in range(m)]
    )
    interactor = RandomInteractor(m, rng)
    active = np.ones(m, bool) if active is None else active
    interactor.reset(np.arange(m), active)
    worlds.run_opening()
    log = []
    for _ in range(n_actions):
        actions = interactor.act(worlds.cursor_pos, worlds.cursor_vel, worlds.pos, worlds.vel, worlds.held)
        frames = worlds.step_action(actions)
        log.append((actions, worlds.held.copy(), worlds.cursor_pos.copy(), worlds.pos.copy(), frames))
    return interactor, log


def test_grabs_drags_and_releases():
    # 400 actions: a throw needs a grab, the waypoints and a coin flip, and 200 actions of 8 worlds saw 0-3 of them
    # (seeds 0-2 give 3-11 throws in 400).
    interactor, log = _run(n_actions=400)
    assert (interactor.grabs >= 1).all(), interactor.grabs
    assert interactor.releases.sum() >= interactor.grabs.sum() - len(interactor.grabs)
    assert interactor.throws.sum() >= 1
    # While held, the puck follows the cursor: it moves a long way and stays near the cursor.
    near, moved = [], []
    for (_, held, cursor, pos, _), (_, _, _, pos_before, _) in zip(log[1:], log[:-1]):
        for w in np.nonzero(held >= 0)[0]:
            near.append(np.linalg.norm(pos[w, held[w]] - cursor[w]))
            moved.append(np.linalg.norm(pos[w, held[w]] - pos_before[w, held[w]]))
    assert len(near) > 200
    assert np.median(near) < 0.5
    assert np.sum(moved) > 20.0


def test_passive_worlds_only_send_none():
    active = np.array([True, False] * 4)
    interactor, log = _run(n_actions=100, active=active)
    actions = np.stack([entry[0] for entry in log])
    assert (actions[:, ~active] == Action.NONE).all()
    assert (actions[:, active] != Action.NONE).any()
    assert (interactor.grabs[~active] == 0).all()


def test_steer_moves_towards_target():
    pos = np.array([[1.0, 1.0], [5.0, 3.0]])
    vel = np.zeros((2, 2))
    target = np.array([[4.0, 1.0], [5.0, 1.0]])
    actions = steer(pos, vel, target, np.ones(2, bool))
    assert list(actions) == [Action.PLUS_X, Action.MINUS_Y]
    assert steer(pos[:1], vel[:1], pos[:1], np.ones(1, bool))[0] == Action.NONE
