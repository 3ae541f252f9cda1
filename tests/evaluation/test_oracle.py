"""The evaluation oracle's answer for a window does not depend on the windows simulated before it or the batch width."""

from __future__ import annotations

import numpy as np
from _contact_windows import contact_trials

from physlearn.data.windows import INPUT_FRAMES
from physlearn.models import oracle
from physlearn.models.oracle import oracle_rollouts

HORIZON = 3
#: 4 windows of interest, then 4 others, scored in 4 slots.
WIDTH = 4


def _rollouts(trials, order: np.ndarray) -> np.ndarray:
    return oracle_rollouts(trials, order, np.zeros(len(order), dtype=int), HORIZON)


def test_a_window_gets_the_same_answer_whatever_ran_before_it_in_its_slot(monkeypatch):
    trials = contact_trials(2 * WIDTH, seed=3, frames=INPUT_FRAMES + HORIZON)
    mine, others = np.arange(WIDTH), np.arange(WIDTH, 2 * WIDTH)
    monkeypatch.setattr(oracle, "ORACLE_WORLDS", WIDTH)
    alone = _rollouts(trials, mine)
    # Twice in a row (the second batch in the slots the first used), and after other windows in the same slots.
    twice = _rollouts(trials, np.concatenate([mine, mine]))
    after_others = _rollouts(trials, np.concatenate([others, mine]))
    np.testing.assert_array_equal(twice[:WIDTH], alone)
    np.testing.assert_array_equal(twice[WIDTH:], alone)
    np.testing.assert_array_equal(after_others[WIDTH:], alone)
    # Twice the width: all eight windows in one batch.
    monkeypatch.setattr(oracle, "ORACLE_WORLDS", 2 * WIDTH)
    wide = _rollouts(trials, np.concatenate([others, mine]))
    np.testing.assert_allclose(wide[WIDTH:], alone, rtol=0, atol=1e-12)
