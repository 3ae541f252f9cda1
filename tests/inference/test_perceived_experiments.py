"""The perceiving learner reads experiments: collisions through the noise, and pucks held near others.

Without its two flags the learner scores only free-motion segments, which stop at any contact and while any puck
is held: a collision (people's mass evidence) or an encroachment (people's force strategy) shows it nothing.
"""

import numpy as np
import pytest
import torch

from physlearn.experimenter.learner import LearnerConfig, load_learner
from physlearn.inference.collisions import CollisionEvidence, PerceivedCollisions
from physlearn.inference.config import SegmentConfig
from physlearn.models.world_latent import MASSES, all_latents
from physlearn.observer.hypotheses import full_space, setup_codes
from physlearn.observer.posterior import log_posterior_from
from physlearn.world.cursor import Action
from physlearn.world.layout import held_so_far
from physlearn.world.setups import HEAVY_CHOICES, WorldSetup
from physlearn.world.start_states import StartState
from physlearn.world.trials import TrialSpec, replay

#: No forces, A heavy: A, at 2 m/s, hits B at rest head on; C and D rest away from both. Each puck has 30 free
#: frames on each side of the collision (B reaches no wall within the 100 frames).
HEAVY_HITS_LIGHT = WorldSetup.parse([0, 0, 0, 0, 0, 0, "A"])
COLLISION_START = StartState(
    pos=np.array([[1.0, 2.0], [2.6, 2.0], [1.0, 3.5], [5.0, 0.6]]), vel=np.array([[2.0, 0], [0, 0], [0, 0], [0, 0]])
)
#: A and B attract, nothing else: the cursor grabs A where it rests (the cursor's start) and holds it; B, 1.3 m
#: away, falls toward it but does not reach it within the 24 actions.
ATTRACTING = WorldSetup.parse([3, 0, 0, 0, 0, 0, "same"])
HOLD_START = StartState(pos=np.array([[3.0, 2.0], [4.3, 2.0], [0.8, 0.8], [5.2, 3.2]]), vel=np.zeros((4, 2)))
HOLD_ACTIONS = [int(Action.CLICK)] + [int(Action.NONE)] * 23
#: A and B rest 1.3 m apart and fall toward each other; C rests against D (1 cm apart, rim to rim), away from both.
RESTING_CONTACT_START = StartState(
    pos=np.array([[2.5, 2.0], [3.8, 2.0], [1.0, 3.2], [1.51, 3.2]]), vel=np.zeros((4, 2))
)
LOG2_MASSES = all_latents()[:, MASSES].astype(np.float64)
#: The perceptual noise (m) the claims are made at: the perceiving learner's before wave 10's calibration (its
#: default now reads one collision more weakly still).
SIGMA = 0.3


def _frames(setup: WorldSetup, start: StartState, actions: list[int]) -> np.ndarray:
    return replay([TrialSpec(setup, start, np.array(actions, dtype=np.int64))])[0]


def _observer(
    frames: np.ndarray, collisions: bool = False, held: bool = False, contacts: bool = False, held_mass: bool = True
):
    """The perceiving learner at SIGMA after ``frames``; every flag off: the learner before wave 10."""
    segments = SegmentConfig(sigma=SIGMA, collisions=collisions, held=held, contacts=contacts, held_mass=held_mass)
    config = LearnerConfig(method="segments", segments=segments)
    inference = load_learner(config).inference()
    for k in range(0, len(frames), 5):  # as the experimenter feeds it: one action at a time
        inference.observe(frames[k : k + 5])
    return inference


def _heavy_marginal(log_like: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
    """The heavy marginal (HEAVY_CHOICES order) of a log-likelihood over the setups (one perceiver's: the first
    row of a (K, H) one), within ``mask``."""
    log_like = np.atleast_2d(log_like)[0]
    space = full_space()
    mask = np.ones(len(log_like), dtype=bool) if mask is None else mask
    p = np.exp(log_like[mask] - log_like[mask].max())
    return np.bincount(space.heavy_codes[mask], weights=p / p.sum(), minlength=len(HEAVY_CHOICES))


@pytest.fixture(scope="module")
def collision_frames():
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield _frames(HEAVY_HITS_LIGHT, COLLISION_START, [int(Action.NONE)] * 19)
    torch.set_num_threads(threads)


def _read(frames: np.ndarray, seed: int) -> CollisionEvidence:
    collisions = PerceivedCollisions(LOG2_MASSES, 30, np.random.default_rng(seed))
    held = held_so_far(frames)
    collisions.update(frames, held[np.maximum(np.arange(len(frames)) - 1, 0)])
    return collisions.evidence


def test_a_collision_seen_through_noise_moves_the_mass_marginal_toward_the_heavy_puck(collision_frames):
    a, b = HEAVY_CHOICES.index("A"), HEAVY_CHOICES.index("B")
    readings = [_read(collision_frames, seed) for seed in range(20)]
    assert all(r.collisions == 1 for r in readings)
    heavy = np.array([_heavy_marginal(r.log_likelihood(SIGMA)) for r in readings])
    # The prior gives each choice 0.2; the light puck loses in every draw, the heavy one wins on average.
    assert heavy[:, a].mean() > 0.3 and heavy[:, b].max() < 0.2 and heavy[:, b].mean() < 0.05
    # Without the noise's draw the balance names the true ratio, and the less noise the surer.
    exact = readings[0]
    zero = np.zeros_like(exact.misfit)
    expected = CollisionEvidence(exact.misfit, zero, zero, 1)
    assert _heavy_marginal(expected.log_likelihood(SIGMA)).argmax() == a
    assert _heavy_marginal(exact.log_likelihood(0.02))[a] > 0.95


def test_a_collision_seen_through_overwhelming_noise_leaves_the_masses_at_the_prior(collision_frames):
    """What the frames cannot show moves nothing: the balance is scored at the impulse that fits best, with no
    Occam term (integrating a flat prior over the impulse favoured equal masses by about 0.2 nats a collision)."""
    evidence = _read(collision_frames, 0)
    zero = np.zeros_like(evidence.noise_dot)
    frames_alone = CollisionEvidence(evidence.misfit, zero, zero, 1)  # the noise-free part of the evidence
    assert np.ptp(frames_alone.log_likelihood(SIGMA)) > 1.0  # at SIGMA the frames tell the masses apart
    for sigma in (1e3, 1e5):
        assert np.ptp(frames_alone.log_likelihood(sigma)) < 1e-4
        assert np.allclose(_heavy_marginal(frames_alone.log_likelihood(sigma)), 0.2, atol=1e-5)


def test_the_collision_evidence_is_scale_free_in_the_masses(collision_frames):
    evidence = _read(collision_frames, 0)
    doubled = PerceivedCollisions(LOG2_MASSES + 1.0, 30, np.random.default_rng(0))
    held = held_so_far(collision_frames)
    doubled.update(collision_frames, held[np.maximum(np.arange(len(collision_frames)) - 1, 0)])
    assert np.allclose(doubled.evidence.log_likelihood(SIGMA), evidence.log_likelihood(SIGMA), rtol=0, atol=1e-9)


def test_the_old_observer_reads_nothing_of_the_collision_and_the_flag_adds_it(collision_frames):
    old, new = _observer(collision_frames), _observer(collision_frames, collisions=True)
    assert old.collisions_read == 0 and new.collisions_read == 1
    # The segments are the same; the old learner's masses, given the true (absent) forces, stay at the prior.
    assert np.array_equal(old.sq_error, new.sq_error) and np.array_equal(old.noise_dot, new.noise_dot)
    force_codes, _ = setup_codes(HEAVY_HITS_LIGHT)
    true_forces = (full_space().force_codes == force_codes).all(axis=1)
    assert np.allclose(_heavy_marginal(old.log_probabilities(), true_forces), 0.2, rtol=0, atol=1e-12)
    moved = _heavy_marginal(new.log_probabilities(), true_forces)
    assert moved[HEAVY_CHOICES.index("B")] < 0.2
    assert np.isclose(np.exp(new.log_probabilities()).sum(), 1.0)


def test_holding_a_puck_near_another_shows_their_force_where_the_old_observer_saw_nothing():
    frames = _frames(ATTRACTING, HOLD_START, HOLD_ACTIONS)
    grabbed = int(np.flatnonzero(frames[:, 2] > 0.5)[0])  # the first frame with A held
    assert (frames[grabbed:, 2] > 0.5).all()
    seen = grabbed + 5  # one action on: the old learner has closed its last segment, the frame before the grab
    old, new = _observer(frames[:seen]), _observer(frames[:seen], held=True)
    before = old.sq_error.copy(), new.frames_scored
    for k in range(seen, len(frames), 5):
        old.observe(frames[k : k + 5])
        new.observe(frames[k : k + 5])
    assert np.array_equal(old.sq_error, before[0]) and old.frames_scored <= 1  # holding shows the old one nothing
    assert new.frames_scored - before[1] > 60
    space = full_space()
    truth = space.index(ATTRACTING)
    assert new.sq_error[truth] < 1e-8  # B's fall is the free step's toward A where it is held
    repelling = space.index(WorldSetup.parse([-3, 0, 0, 0, 0, 0, "same"]))
    expected_log_odds = (new.sq_error[repelling] - new.sq_error[truth]) / (2 * SIGMA**2)
    assert expected_log_odds > 1.0


def test_pucks_resting_in_contact_no_longer_hide_a_free_pair_from_the_learner():
    frames = _frames(ATTRACTING, RESTING_CONTACT_START, [int(Action.NONE)] * 24)
    old, new = _observer(frames, collisions=True, held=True), _observer(frames, collisions=True, contacts=True)
    assert old.frames_scored == 0  # C against D ends every segment of the whole world
    assert new.frames_scored > 60
    space = full_space()
    truth = space.index(ATTRACTING)
    assert new.sq_error[truth] < 1e-8  # A and B rolled by the free step, C and D driven as seen
    repelling = space.index(WorldSetup.parse([-3, 0, 0, 0, 0, 0, "same"]))
    assert (new.sq_error[repelling] - new.sq_error[truth]) / (2 * SIGMA**2) > 1.0
    # C and D are never scored: setups that differ only in their pair's force read alike
    cd_repels = space.index(WorldSetup.parse([3, 0, 0, 0, 0, -3, "same"]))
    assert new.sq_error[cd_repels] == pytest.approx(new.sq_error[truth], abs=1e-9)


def test_with_no_hold_and_no_collision_the_flags_change_nothing():
    frames = _frames(ATTRACTING, StartState(pos=HOLD_START.pos, vel=np.zeros((4, 2))), [int(Action.NONE)] * 12)
    old, new = _observer(frames), _observer(frames, collisions=True, held=True, contacts=True)
    assert new.collisions_read == 0 and old.frames_scored == new.frames_scored > 0
    assert np.array_equal(old.evidence().positions.sq_error, new.evidence().positions.sq_error)
    assert np.array_equal(old.log_probabilities(), new.log_probabilities())
    evidence = old.evidence().positions
    assert np.array_equal(old.log_probabilities(), log_posterior_from(evidence, old.config.sigma, old.config.sigma))


def test_a_line_in_damped_time_gives_a_damped_pucks_velocity_at_its_end():
    """A once-held puck keeps the held damping: its speed falls by a sixth a frame, and the line through its
    positions in damped time still gives its velocity at the line's end exactly, before and after that frame."""
    from physlearn.inference.collisions import _damped_time, _slope_weights
    from physlearn.world.constants import DT, HELD_DAMPING

    factors = np.full(80, 1.0 - DT * HELD_DAMPING)
    vel, pos = np.zeros(80), np.zeros(80)
    vel[0] = 9.0
    for s in range(1, 80):  # Box2D's order: damp, then move
        vel[s] = factors[s] * vel[s - 1]
        pos[s] = pos[s - 1] + DT * vel[s]
    after, before = np.arange(40, 70), np.arange(11, 41)
    assert np.isclose(_slope_weights(_damped_time(factors, after, 40)) @ pos[after], vel[40], rtol=1e-9)
    assert np.isclose(_slope_weights(_damped_time(factors, before, 40)) @ pos[before], vel[40], rtol=1e-9)
    # A straight line through the same frames reads a fraction of it (the bias the damped time removes).
    assert _slope_weights(after.astype(float)) @ pos[after] < 0.2 * vel[40]


@pytest.mark.parametrize(("heavy", "pushes"), [("B", 4), ("A", 6)])
def test_a_puck_pushed_into_another_and_let_go_shows_the_true_heavy_puck(heavy, pushes):
    """The cursor grabs A, pushes it toward B at rest for ``pushes`` actions and lets go; A, damped as once held,
    hits B. Without the noise's draw the momentum balance names the true heavy puck (a straight line through A's
    damped positions named A in the first case, at 0.02 m)."""
    setup = WorldSetup.parse([0, 0, 0, 0, 0, 0, heavy])
    start = StartState(pos=np.array([[3.0, 2.0], [4.0, 2.0], [0.8, 0.8], [5.2, 3.2]]), vel=np.zeros((4, 2)))
    actions = [int(Action.CLICK)] + [int(Action.PLUS_X)] * pushes + [int(Action.CLICK)] + [int(Action.NONE)] * 16
    evidence = _read(_frames(setup, start, actions), 0)
    assert evidence.collisions >= 1
    zero = np.zeros_like(evidence.noise_dot)
    exact = CollisionEvidence(evidence.misfit, zero, zero, evidence.collisions)
    assert _heavy_marginal(exact.log_likelihood(0.01))[HEAVY_CHOICES.index(heavy)] > 0.95


@pytest.mark.parametrize("heavy", ["A", "B"])
def test_shaking_a_held_puck_shows_its_mass(heavy):
    """The cursor grabs A and shakes it for 24 actions, away from the others; no forces. How A follows the cursor's
    pull shows its mass: heavy, it is named; light, it is ruled out. Without held_mass the held puck is not scored
    and the mass marginal stays near the prior."""
    setup = WorldSetup.parse([0, 0, 0, 0, 0, 0, heavy])
    start = StartState(pos=np.array([[3.0, 2.0], [4.6, 3.2], [0.8, 0.8], [5.2, 0.8]]), vel=np.zeros((4, 2)))
    shake = [Action.PLUS_X, Action.PLUS_X, Action.MINUS_X, Action.MINUS_X, Action.PLUS_Y, Action.PLUS_Y]
    shake += [Action.MINUS_Y, Action.MINUS_Y]
    frames = _frames(setup, start, [int(Action.CLICK)] + [int(a) for a in shake] * 3 + [int(Action.NONE)] * 3)
    a = HEAVY_CHOICES.index("A")
    read = _heavy_marginal(_observer(frames, held=True, contacts=True).log_probabilities())
    unread = _heavy_marginal(_observer(frames, held=True, contacts=True, held_mass=False).log_probabilities())
    assert read[a] > 0.9 if heavy == "A" else read[a] < 0.05
    assert 0.1 < unread[a] < 0.3
