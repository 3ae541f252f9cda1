"""The scripted experimenters: the judge's agent kinds, coded by the strategy coder as the experiments they are."""

import numpy as np
import pytest

from physlearn.agents.experiments import ScriptedExperimenter, question_pair
from physlearn.experiments.pretraining import held_out_worlds
from physlearn.judge.play import play_trial
from physlearn.judge.policies import AgentSpec, build_policy, check_specs
from physlearn.observer.strategies import code_trial
from physlearn.world.constants import FPS, PUCK_RADIUS
from physlearn.world.layout import HELD, POS, puck_view
from physlearn.world.setups import WorldSetup
from physlearn.world.start_states import sample_start

N_WORLDS = 6
FRAMES = 1200  # 20 s: the first periods, and a rest between them


def _trials(kind: str, questions: list) -> list:
    setups = [WorldSetup.parse(w) for w in held_out_worlds(N_WORLDS, 0)]
    starts = [sample_start(np.random.default_rng(k)) for k in range(N_WORLDS)]
    frames = play_trial(ScriptedExperimenter(kind, kind), setups, starts, questions, FRAMES)
    return [code_trial(f) for f in frames]


def test_a_force_question_names_its_pair():
    assert question_pair("force:BD") == (1, 3)
    assert question_pair("mass") is None and question_pair(None) is None


def test_encroach_on_a_force_question_holds_the_asked_pucks_and_is_coded_encroaching():
    trials = _trials("encroach", [{"kind": "force", "pair": "AC"}] * N_WORLDS)
    periods = [p for trial in trials for p in trial]
    assert all(1 <= len(trial) <= 3 for trial in trials)  # people: 2.5-3.9 in 45 s
    assert {p.puck for p in periods} == {0, 2}  # A and C by turns, nothing else
    # An approach, coded encroaching, or knocking where another puck ran into it (at first every puck is fast) ...
    assert sum(bool({"encroaching", "knocking"} & set(p.flags)) for p in periods) >= 0.8 * len(periods)
    later = [p for trial in trials for p in trial[1:]]  # ... and once the pucks are calmer, encroaching
    assert sum("encroaching" in p.flags for p in later) >= 0.6 * len(later), [p.flags for p in periods]


def test_throw_cycles_over_pucks_and_its_periods_end_fast():
    trials = _trials("throw", [{"kind": "mass"}] * N_WORLDS)
    periods = [p for trial in trials for p in trial]
    assert all(len({p.puck for p in trial}) == len(trial) >= 2 for trial in trials)  # the pair cycle: A, then C
    thrown = sum(bool({"throwing", "launching"} & set(p.flags)) for p in periods)
    assert thrown >= 0.7 * len(periods), [p.flags for p in periods]


@pytest.mark.parametrize("kind", ["encroach", "throw", "drop"])
def test_the_judge_builds_the_scripted_kinds_with_no_checkpoint(kind):
    spec = AgentSpec(kind, kind)
    check_specs([spec])
    policy = build_policy(spec, 0)
    assert isinstance(policy, ScriptedExperimenter) and policy.experiment == kind and not spec.trained_in_run


def test_drop_carries_the_asked_pucks_briefly_and_lets_go_near_the_partner():
    setups = [WorldSetup.parse(w) for w in held_out_worlds(N_WORLDS, 0)]
    starts = [sample_start(np.random.default_rng(k)) for k in range(N_WORLDS)]
    questions = [{"kind": "force", "pair": "AC"}] * N_WORLDS
    trials = play_trial(ScriptedExperimenter("drop", "drop"), setups, starts, questions, FRAMES)
    gaps, codes = [], []
    for frames in trials:
        periods = code_trial(frames)
        assert len(periods) >= 5  # a 2.5 s cycle: many more periods than encroach's long holds
        pucks = puck_view(frames)[:, :, POS]
        # At first every puck is fast (the first carry chases its partner); the last may be cut by the trial's end.
        for period in [p for p in periods[1:] if p.end < len(frames)]:
            assert period.puck in (0, 2) and period.end - period.start <= 1.2 * FPS
            partner = 2 - period.puck
            gaps.append(np.linalg.norm(pucks[period.end, period.puck] - pucks[period.end, partner]) - 2 * PUCK_RADIUS)
            codes.append(period.code)
    assert np.median(gaps) <= 0.3, np.round(gaps, 2)  # let go near the partner (rim to rim, m) ...
    assert "throwing" not in codes  # ... not thrown at it
    assert max(set(codes), key=codes.count) == "encroaching", codes  # the coder: mostly brought towards it


def test_the_judge_builds_random_skills_that_hold_pucks_and_repeat_by_seed():
    """Random skills (the skills experimenter before it learns) grab and hold pucks, as random actions hardly do."""
    spec = AgentSpec("rs", "random_skills", skill_repeat=6)
    check_specs([spec])
    assert not spec.trained_in_run
    setups = [WorldSetup.parse(w) for w in held_out_worlds(N_WORLDS, 0)]
    starts = [sample_start(np.random.default_rng(k)) for k in range(N_WORLDS)]

    def trial(seed: int) -> np.ndarray:
        return np.asarray(play_trial(build_policy(spec, seed), setups, starts, None, 600))

    first, again, other = trial(0), trial(0), trial(1)
    np.testing.assert_array_equal(first, again)
    assert not np.array_equal(first, other)
    holding = (first[..., HELD] > 0.5).mean()
    assert 0.1 < holding < 0.6, holding  # measured 0.2-0.33 in the experimenter's evaluations
