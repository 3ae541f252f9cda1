"""The cursor's motion, grabbing the nearest puck in reach, dragging and letting go."""

from __future__ import annotations

import numpy as np
import pytest

from physlearn.world.constants import CURSOR_START, DT, FREE_DAMPING, HELD_DAMPING, PUCK_AREA
from physlearn.world.cursor import Action, move_cursors
from physlearn.world.layout import CURSOR, HELD, POS, VEL, puck_view
from physlearn.world.simulator import NOTHING_HELD
from physlearn.world.start_states import StartState

from .helpers import PARKED, run_frames, world


def test_cursor_pushes_and_decays():
    pos = np.array([[3.0, 2.0]])
    vel = np.zeros((1, 2))
    for _ in range(3):
        move_cursors(pos, vel, np.array([Action.PLUS_X]))
    assert vel[0].tolist() == [3.0, 0.0]
    assert pos[0, 0] == pytest.approx(3.0 + (1 + 2 + 3) * DT)
    move_cursors(pos, vel, np.array([Action.PLUS_Y]))
    assert vel[0] == pytest.approx([2.7, 1.0])
    move_cursors(pos, vel, np.array([Action.NONE]))
    assert vel[0] == pytest.approx([2.43, 0.9])


def test_cursor_is_clamped_to_the_arena():
    pos = np.array([[5.99, 3.99]])
    vel = np.array([[50.0, 50.0]])
    move_cursors(pos, vel, np.array([Action.PLUS_X]))
    assert pos[0].tolist() == [6.0, 4.0]


def _with_puck_under_cursor(offset=(0.1, 0.0)):
    pos = PARKED.copy()
    pos[2] = np.add(CURSOR_START, offset)
    return world(pos=pos)


def test_click_grabs_the_puck_in_reach_and_second_click_lets_go():
    pos = PARKED.copy()
    pos[1] = (3.2, 2.0)  # 0.2 m away, in reach
    pos[3] = (2.7, 2.0)  # 0.3 m away: nearer than the parked ones, out of reach
    worlds = world(pos=pos)
    frames = run_frames(worlds, 5, Action.CLICK)
    assert worlds.held[0] == 1
    assert frames[0, HELD].tolist() == [0, 1, 0, 0]  # held already in the click's own frame
    run_frames(worlds, 5, Action.CLICK)
    assert worlds.held[0] == NOTHING_HELD


def test_click_out_of_reach_grabs_nothing():
    worlds = _with_puck_under_cursor(offset=(0.26, 0.0))
    run_frames(worlds, 5, Action.CLICK)
    assert worlds.held[0] == NOTHING_HELD


def test_click_acts_only_on_the_first_frame_of_its_action():
    worlds = _with_puck_under_cursor()
    # A CLICK action held over several frames toggles once, not five times.
    frames = run_frames(worlds, 5, Action.CLICK)
    assert frames[:, HELD].sum(axis=0).tolist() == [0, 0, 5, 0]


def test_drag_impulse_pulls_the_held_puck_towards_the_cursor():
    worlds = _with_puck_under_cursor(offset=(0.2, 0.0))
    frame = run_frames(worlds, 1, Action.CLICK)[0]
    pull = frame[CURSOR] - puck_view(frame)[2, POS]
    assert worlds.vel[0, 2] == pytest.approx(0.2 * pull / PUCK_AREA)  # applied after the record
    next_frame = run_frames(worlds, 1, Action.NONE)[0]
    assert puck_view(next_frame)[2, VEL] == pytest.approx(0.2 * pull / PUCK_AREA * (1 - DT * HELD_DAMPING))


def test_dragged_puck_follows_the_cursor_and_flies_on_when_let_go():
    worlds = _with_puck_under_cursor()
    run_frames(worlds, 5, Action.CLICK)
    start_x = worlds.pos[0, 2, 0]
    run_frames(worlds, 5, Action.PLUS_X)
    frames = run_frames(worlds, 55, Action.NONE)
    puck = puck_view(frames)[:, 2]
    assert puck[-1, 0] - start_x > 0.5  # dragged along +x
    assert np.linalg.norm(frames[-1, CURSOR] - puck[-1, POS]) < 0.1
    run_frames(worlds, 10, Action.PLUS_X)
    run_frames(worlds, 5, Action.CLICK)  # let go while moving: a throw
    assert worlds.held[0] == NOTHING_HELD
    assert worlds.vel[0, 2, 0] > 0.5


def test_a_puck_let_go_keeps_the_held_damping_as_in_the_reference():
    """control_world.js sets a grabbed body's damping to 10 and never sets it back (the reset it meant to do
    compares a frame index with an undefined length), so a puck once held stays damped; the reference
    trajectories show it (a released puck keeps 1 - 10/60 of its speed per step)."""
    worlds = _with_puck_under_cursor()
    run_frames(worlds, 5, Action.CLICK)
    run_frames(worlds, 10, Action.PLUS_X)
    run_frames(worlds, 5, Action.CLICK)  # let go
    assert worlds.held[0] == NOTHING_HELD
    before = worlds.vel[0].copy()
    run_frames(worlds, 1, Action.NONE)
    assert worlds.vel[0, 2] == pytest.approx(before[2] * (1 - DT * HELD_DAMPING), rel=1e-12)
    assert worlds.vel[0, 0] == pytest.approx(before[0] * (1 - DT * FREE_DAMPING), rel=1e-12)
    # A new episode forgets it.
    worlds.reset_worlds([0], [worlds.setups[0]], [StartState(PARKED.copy(), np.ones((4, 2)))])
    assert not worlds.damped.any()
