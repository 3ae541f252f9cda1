"""The setups-last rollout is the model's free step: the same world step, laid out for thousands of setups."""

import numpy as np
import pytest
import torch

from physlearn.data.windows import INPUT_FRAMES
from physlearn.inference.config import SegmentConfig
from physlearn.inference.rollout import SetupRollout
from physlearn.inference.segments import SegmentObserver
from physlearn.models.config import ModelConfig
from physlearn.models.factory import build_predictor
from physlearn.models.world_latent import all_latents
from physlearn.world.cursor import Action
from physlearn.world.layout import PUCKS
from physlearn.world.setups import WorldSetup
from physlearn.world.start_states import StartState, sample_start
from physlearn.world.trials import TrialSpec, replay


def test_the_rollout_takes_the_models_free_step_under_every_setup():
    torch.manual_seed(0)
    config = ModelConfig(kind="relational")
    config.relational.conditioned = True
    model = build_predictor(config)
    latents = torch.from_numpy(all_latents()[::37].copy())  # 99 setups: force and mass patterns mixed
    h = len(latents)
    rollout = SetupRollout(latents)
    rng = np.random.default_rng(0)
    for trial in range(20):  # start states as the world draws them, some pucks damped as once-held ones
        start = sample_start(rng)
        pucks = torch.from_numpy(np.concatenate([start.pos, start.vel], axis=1)).float()
        damped = torch.from_numpy(rng.random(4) < 0.5)
        frames = torch.zeros(h, INPUT_FRAMES, 22)
        frames[:, :, PUCKS] = pucks.reshape(-1)
        expected = model.free_step(frames, latents, damped.expand(h, -1)).reshape(h, 4, 4)
        pos, vel = rollout.step(*rollout.start(pucks), damped)
        got = torch.cat([pos, vel], dim=1).permute(2, 0, 1)  # (H, 4, 4)
        assert torch.allclose(got, expected, rtol=1e-6, atol=1e-6), trial
    # The setups' steps differ (their forces do), so the agreement is not one shared path.
    assert (got - got[0]).abs().max() > 1e-4


def _pushed_into_contact():
    """Frames in which every path of the segment rollout runs: A grabbed, shaken toward B and let go (the cursor's
    pull on a held puck, a collision), while C rests against D (a contact: driven pucks); A attracts B."""
    setup = WorldSetup.parse([3, 0, 0, 0, 0, -3, "B"])
    start = StartState(pos=np.array([[3.0, 2.0], [4.2, 2.3], [1.0, 3.2], [1.51, 3.2]]), vel=np.zeros((4, 2)))
    pushes = [Action.PLUS_X, Action.PLUS_X, Action.MINUS_X, Action.PLUS_Y, Action.PLUS_X, Action.PLUS_X]
    actions = [Action.CLICK, *pushes, Action.CLICK] + [Action.NONE] * 24
    return replay([TrialSpec(setup, start, np.array([int(a) for a in actions], dtype=np.int64))])[0]


@pytest.mark.parametrize(("held_mass", "perceivers"), [(True, 3), (False, 1)])
def test_the_compiled_segment_rollout_and_sums_give_the_reference_evidence_to_the_bit(held_mass, perceivers):
    """The segment observer's compiled path (:meth:`SetupRollout.roll_segment`, :func:`segment_sums`) against the
    tensor code it replaced (``reference=True``), on all 3,645 setups (torch's rounding differs in a tensor's last
    columns, so fewer setups would test less): the same evidence, bit for bit, held puck pulled or driven, for the
    judge's several perceivers and the experimenters' one."""
    frames = _pushed_into_contact()
    assert (frames[:, 2] > 0.5).sum() > 20  # A is held for a while
    torch.manual_seed(0)
    model_config = ModelConfig(kind="relational")
    model_config.relational.conditioned = True
    model = build_predictor(model_config)
    config = SegmentConfig(perceivers=perceivers, held_mass=held_mass)
    readers = [SegmentObserver(model, torch.ones(4), config, reference=reference) for reference in (False, True)]
    for reader in readers:
        reader.observe(frames)
    fast, reference = readers
    assert reference.frames_scored > 100 and fast.frames_scored == reference.frames_scored
    assert fast.sq_error.tobytes() == reference.sq_error.tobytes()
    assert fast.noise_dot.tobytes() == reference.noise_dot.tobytes()
    assert len(np.unique(reference.sq_error)) > 1000  # the setups' rollouts differ: the sums are not one shared value
