"""The observer's replay agrees with the simulator, and its posterior concentrates on the truth."""

from __future__ import annotations

import numpy as np
import pytest

from physlearn.errors import InputError
from physlearn.observer.config import ObserverConfig
from physlearn.observer.hypotheses import FORCE_NAMES, full_space
from physlearn.observer.posterior import Posterior, check_frames
from physlearn.observer.replay import initial_spin
from physlearn.observer.trials import make_trials
from physlearn.paths import BOX2D_TRAJECTORIES
from physlearn.world.constants import CENTRE_X_MIN, PUCK_RADIUS
from physlearn.world.cursor import Action
from physlearn.world.fidelity import load_reference_cases
from physlearn.world.layout import FRAME_SIZE, pack_frames
from physlearn.world.setups import WorldSetup
from physlearn.world.start_states import StartState
from physlearn.world.trials import TrialSpec, replay
from physlearn.world.walls import CONTACT_ARM


@pytest.fixture(scope="module")
def interactive():
    """Two 305-frame trials played by the random interactor (float32, as data sets hold them)."""
    return make_trials(2, 305, True, seed=3)


def _space_around(truth: WorldSetup, n_others: int = 11):
    space = full_space()
    t = space.index(truth)
    others = [k for k in range(0, len(space), len(space) // n_others) if k != t][:n_others]
    return space.subset([t] + others)


def test_true_setup_replay_is_the_simulator_itself():
    """A trial with grabs, drags and releases (float64 frames): the true setup's replay is exact, others are not."""
    rng = np.random.default_rng(7)
    setup = WorldSetup((3.0, 0.0, -3.0, 0.0, 3.0, 0.0), "B")
    start = StartState(
        np.array([[3.1, 2.0], [1.0, 1.0], [5.0, 3.0], [1.0, 3.0]]),
        np.array([[0.0, 0.0], [8.0, -3.0], [-4.0, 5.0], [6.0, 9.0]]),
    )
    actions = [Action.CLICK] + list(rng.choice([1, 2, 3, 4], size=40)) + [Action.CLICK] + [0] * 20
    frames = replay([TrialSpec(setup, start, np.array(actions))])[0]
    assert frames[10:40, 2:6].sum() > 0, "the trial holds a puck"
    for segment in (5, 30, len(frames)):
        for skip in (False, True):
            posterior = Posterior(ObserverConfig(segment_frames=segment, perception_noise=False), _space_around(setup))
            posterior.worlds.skip_free_contact_solve = skip
            posterior.observe(frames)
            # The contact solve on every frame, or the free-flight shortcut: bit for bit either way.
            assert posterior.sq_error[0] == 0.0
            assert (posterior.sq_error[1:] > 1e-4).all()


def test_true_setup_replay_fits_float32_data(interactive):
    frames, setups = interactive
    for trial, setup in zip(frames, setups):
        posterior = Posterior(ObserverConfig(perception_noise=False), _space_around(setup))
        posterior.observe(trial)
        assert posterior.sq_error[0] < 1e-6 * len(trial)
        assert posterior.sq_error[0] < posterior.sq_error[1:].min()


def test_posterior_concentrates_on_the_truth_as_frames_accumulate(interactive):
    frames, setups = interactive
    space = full_space()
    for k, (trial, setup) in enumerate(zip(frames, setups)):
        posterior = Posterior(ObserverConfig(sigma=0.2, seed=k), space)
        p_true, entropy = [], []
        for stop in (1, 60, 150, 305):
            posterior.observe(trial[posterior.frames_seen : stop])
            judgement = posterior.judge(setup)
            p_true.append(judgement.p_true)
            entropy.append(judgement.entropy)
            np.testing.assert_allclose(judgement.force_marginals.sum(axis=1), 1.0, atol=1e-9)
            assert judgement.heavy_marginal.sum() == pytest.approx(1.0)
            assert np.exp(posterior.log_probabilities()).sum() == pytest.approx(1.0)
        assert entropy[0] == pytest.approx(np.log(len(space)))
        assert p_true[0] == pytest.approx(1.0 / len(space))
        assert entropy[-1] < entropy[1] < entropy[0]
        print(p_true, entropy)
        assert p_true[-1] > 0.2 and p_true[-1] > p_true[1] > p_true[0]
        # The truth ends first or second of the 3,645 setups (second in both trials: a puck once held keeps the
        # held damping, as in the reference, and moves too little afterwards to show all its pair forces).
        log_p = posterior.log_probabilities()
        assert (log_p > log_p[space.index(setup)]).sum() <= 1
        assert judgement.mass_correct and judgement.force_correct.sum() >= 5


def test_any_chunking_gives_the_same_evidence(interactive):
    frames, setups = interactive
    space = _space_around(setups[0])
    whole = Posterior(ObserverConfig(seed=5), space)
    whole.observe(frames[0])
    pieces = Posterior(ObserverConfig(seed=5), space)
    for start in range(0, len(frames[0]), 7):
        pieces.observe(frames[0][start : start + 7])
    np.testing.assert_array_equal(whole.sq_error, pieces.sq_error)
    np.testing.assert_array_equal(whole.noise_dot, pieces.noise_dot)


def test_rescoring_at_another_sigma_equals_observing_with_it(interactive):
    """The sigma sweep's shortcut (A and B kept per hypothesis) is exact for the same noise draw."""
    frames, setups = interactive
    space = _space_around(setups[1])
    at_small = Posterior(ObserverConfig(sigma=0.1, seed=2), space)
    at_large = Posterior(ObserverConfig(sigma=0.8, seed=2), space)
    at_small.observe(frames[1])
    at_large.observe(frames[1])
    np.testing.assert_allclose(at_small.log_probabilities(0.8), at_large.log_probabilities(), atol=1e-9)
    # and it is the Gaussian log likelihood of the noisy positions, up to a constant
    assert not np.allclose(at_small.log_probabilities(), at_large.log_probabilities())


def test_update_returns_the_entropy_drop(interactive):
    frames, setups = interactive
    posterior = Posterior(ObserverConfig(sigma=0.3), _space_around(setups[0]))
    posterior.observe(frames[0][:1])
    drops = []
    for start in range(1, 101, 5):
        before = posterior.entropy()
        drops.append(posterior.update(frames[0][start : start + 5]))
        assert drops[-1] == pytest.approx(before - posterior.entropy())
    assert sum(drops) > 0.5


def test_first_frame_spin_guess():
    """A puck at the left wall moving away from it rolls (contact point at rest); interior pucks do not spin."""
    pos = np.array([[CENTRE_X_MIN + 0.01, 2.0], [3.0, 2.0], [4.0, 1.0], [2.0, 3.0]])
    vel = np.array([[2.0, 1.5], [1.0, 1.0], [0.0, -2.0], [0.0, 0.0]])
    frame = pack_frames(np.array([3.0, 2.0]), np.zeros(4), pos, vel)
    spin = initial_spin(frame)
    assert spin[1:].tolist() == [0.0, 0.0, 0.0]
    assert spin[0] != 0.0
    # contact point velocity along the wall: v_y + omega x r, r = (-arm, 0)  ->  v_y - omega * arm = 0
    assert vel[0, 1] - spin[0] * CONTACT_ARM == pytest.approx(0.0, abs=1e-12)
    assert PUCK_RADIUS > CONTACT_ARM


def test_bad_frames_are_input_errors():
    with pytest.raises(InputError, match="shape"):
        check_frames(np.zeros((10, 21)))
    bad = np.zeros((10, FRAME_SIZE))
    bad[3, 8] = np.nan
    with pytest.raises(InputError, match=r"frames\[3\]: column 8"):
        check_frames(bad)


def test_force_names_follow_strength_order():
    assert FORCE_NAMES == ("repel", "none", "attract")


def test_moving_pucks_without_the_pair_solve_where_no_contact_is_possible_changes_nothing(interactive):
    """The free-flight shortcut against the full contact solve on every frame, over trials with collisions and
    drags: bit for bit the same evidence."""
    frames, setups = interactive
    for trial, setup in zip(frames, setups):
        space = _space_around(setup, n_others=30)
        errors = []
        for skip in (True, False):
            posterior = Posterior(ObserverConfig(seed=1), space)
            posterior.worlds.skip_free_contact_solve = skip
            posterior.observe(trial)
            errors.append(posterior.sq_error)
        np.testing.assert_array_equal(errors[0], errors[1])


def test_true_setup_replays_trials_whose_contact_order_depends_on_the_first_step():
    """Public cases 5007 and 5010: their collisions' constraint order depends on the broad phase's history from
    before the first frame (the world is made one step earlier); a replay that started its broad phase afresh at
    the first frame drifted from the world's own frames (squared error 39 and 2), one that takes that step does not."""
    cases = load_reference_cases(BOX2D_TRAJECTORIES)
    space = full_space()
    for case in (cases[7], cases[10]):
        spec = TrialSpec.parse(case)
        frames = replay([spec])[0]
        posterior = Posterior(ObserverConfig(perception_noise=False), space.subset([space.index(spec.setup)]))
        posterior.observe(frames)
        assert posterior.sq_error[0] == 0.0
