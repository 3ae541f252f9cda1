"""The stateless skills in real simulated worlds: reach grabs, bring_to encroaches, throw_at throws."""

import numpy as np
import pytest

from physlearn.agents.skills import SKILLS, skill_actions, skill_index
from physlearn.envs.episodes import EpisodeBatch
from physlearn.world.constants import PUCK_RADIUS
from physlearn.world.cursor import Action
from physlearn.world.layout import POS, VEL, puck_view
from physlearn.world.setups import random_setup
from physlearn.world.start_states import sample_starts

N_WORLDS = 8
B, C = 1, 2


def _worlds(seed: int = 3) -> EpisodeBatch:
    rng = np.random.default_rng(seed)
    episode = EpisodeBatch(N_WORLDS, end_on_catch=False, max_actions=None)
    episode.begin([random_setup(rng) for _ in range(N_WORLDS)], sample_starts(rng, N_WORLDS))
    return episode


def _repeat(episode: EpisodeBatch, name: str, actions: int) -> None:
    for _ in range(actions):
        episode.step(skill_actions(np.full(N_WORLDS, skill_index(name)), episode.obs))


def _holding_b(seed: int = 3) -> EpisodeBatch:
    episode = _worlds(seed)
    _repeat(episode, "reach_B", 40)
    assert (episode.held == B).all()
    return episode


def test_the_menu_names_every_puck_once_per_targeted_skill():
    assert SKILLS[0] == "wait" and SKILLS[-1] == "release"
    for verb in ("reach", "bring_to", "throw_at"):
        assert [s for s in SKILLS if s.startswith(verb)] == [f"{verb}_{p}" for p in "ABCD"]


@pytest.mark.parametrize("seed", [3, 11])
def test_reach_grabs_its_puck_from_random_starts(seed):
    episode = _worlds(seed)
    grabbed = np.full(N_WORLDS, -1)
    for k in range(40):
        episode.step(skill_actions(np.full(N_WORLDS, skill_index("reach_B")), episode.obs))
        grabbed[(grabbed < 0) & (episode.held == B)] = k
    assert (grabbed >= 0).all(), grabbed  # every world holds B within 40 actions (3.3 s) ...
    assert (episode.held == B).all()  # ... and keeps it: reach on the held target does nothing


def test_reach_lets_go_of_another_puck_first():
    episode = _holding_b()
    actions = skill_actions(np.full(N_WORLDS, skill_index("reach_C")), episode.obs)
    assert (actions == Action.CLICK).all()


def test_bring_to_brings_the_held_puck_near_its_target():
    episode = _holding_b()
    gaps = []
    for _ in range(60):
        episode.step(skill_actions(np.full(N_WORLDS, skill_index("bring_to_C")), episode.obs))
        pucks = puck_view(episode.obs[:, -1])
        gaps.append(np.linalg.norm(pucks[:, B, POS] - pucks[:, C, POS], axis=-1) - 2 * PUCK_RADIUS)
    gaps = np.array(gaps[20:])  # (actions, worlds) after getting there: rims a puck gap or two apart
    assert (episode.held == B).all()
    # C is free (and repelled in some worlds), so B follows it: mostly near, at times touching-close.
    assert np.median(np.median(gaps, axis=0)) <= 0.5 and np.median(gaps.min(axis=0)) <= 0.1, gaps


def test_throw_at_releases_the_held_puck_fast_towards_its_target():
    episode = _holding_b()
    _repeat(episode, "bring_to_A", 20)  # somewhere else than where reach left it
    released = np.zeros(N_WORLDS, dtype=bool)
    speed, heading = np.zeros(N_WORLDS), np.zeros(N_WORLDS)
    for _ in range(60):
        before = puck_view(episode.obs[:, -1].copy())
        episode.step(skill_actions(np.full(N_WORLDS, skill_index("throw_at_C")), episode.obs))
        now = ~released & (episode.held < 0)
        vel, to_c = before[:, B, VEL], before[:, C, POS] - before[:, B, POS]
        speed[now] = np.linalg.norm(vel[now], axis=-1)
        heading[now] = (vel * to_c).sum(-1)[now] / (speed[now] * np.linalg.norm(to_c[now], axis=-1))
        released |= now
    assert released.all()
    assert (speed >= 2.5).all() and (heading >= 0.9).all(), (speed, heading)


def test_skills_without_sense_here_do_nothing():
    episode = _holding_b()
    for name in ("bring_to_B", "throw_at_B", "reach_B", "wait"):
        assert (skill_actions(np.full(N_WORLDS, skill_index(name)), episode.obs) == Action.NONE).all(), name
    free = _worlds()
    for name in ("bring_to_C", "throw_at_C", "release"):
        assert (skill_actions(np.full(N_WORLDS, skill_index(name)), free.obs) == Action.NONE).all(), name


def test_skill_actions_is_vectorised_over_worlds():
    episode = _holding_b()
    _repeat(episode, "bring_to_D", 5)
    skills = np.arange(N_WORLDS) % len(SKILLS)
    together = skill_actions(skills, episode.obs)
    alone = [skill_actions(skills[k : k + 1], episode.obs[k : k + 1])[0] for k in range(N_WORLDS)]
    assert together.dtype == np.int64 and together.shape == (N_WORLDS,)
    assert together.tolist() == alone
    assert skill_actions(skills, episode.obs[:, -1]).shape == (N_WORLDS,)  # one frame a world also works


def test_bad_skill_indices_are_refused():
    with pytest.raises(ValueError, match="indices"):
        skill_actions(np.array([len(SKILLS)]), np.zeros((1, 22)))
