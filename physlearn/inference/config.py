"""How a world is inferred online: the method, and each method's settings (docs/conditioned.md)."""

from __future__ import annotations

from dataclasses import dataclass

from physlearn.config import option
from physlearn.observer.config import DEFAULT_SEGMENT_FRAMES, DEFAULT_SIGMA, MAX_SIGMA, MIN_SIGMA, ObserverConfig

METHODS = ("gradient", "observer", "segments", "ideal")
ADAPT = ("world", "world+network")
WINDOWS = ("network", "free", "both")
#: The perceiving learner's perceptual noise (m): the ``segments`` inference (collisions, held pucks and contacts
#: read, the defaults) at this sigma reads passive play about as well as Bramley et al.'s passive viewers (force
#: 0.61, mass 0.45 after one 30 s trial). Measured with scripts/calibrate_segments.py --collisions --held --contacts
#: on 40 passive trials (20 worlds x 2 starts): 0.57 / 0.47 at 0.8, against 0.61 / 0.53 at 0.6 and 0.54 / 0.45 at
#: 1.0 (docs/perceiving.md). It was 0.5 before contacts were read (0.58 / 0.50 then), 0.3 before collisions and
#: held pucks were.
PERCEIVING_SIGMA = 0.8


@dataclass
class GradientConfig:
    """Gradient steps on z against the recent frames' loss (:mod:`physlearn.inference.gradient`)."""

    lr: float = option(0.05, "Adam learning rate of z", min=0.0)
    steps_per_frame: float = option(0.25, "Adam steps per observed frame (each observe() call)", min=0.0)
    min_steps: int = option(20, "at least this many steps per observe() call", min=0)
    max_steps: int = option(200, "at most this many steps per observe() call", min=1)
    recent_frames: int = option(600, "the loss is over the windows of the last this many frames; 0: all", min=0)
    windows: str = option(
        "free",
        "which recent windows the loss is over, and how they are predicted: network (all, by the network); free "
        "(free motion only, by the world's free step with z's pair forces: exact under the true z); both (free ones "
        "by the free step, the others by the network)",
        choices=WINDOWS,
    )
    batch: int = option(256, "windows per step, drawn from the recent ones (all where fewer)", min=1)
    network_lr: float = option(3e-4, "Adam learning rate of the network with adapt world+network", min=0.0)
    seed: int = option(0, "seed of the windows drawn per step", min=0, max=2**32 - 1)


@dataclass
class LearnedObserverConfig:
    """The posterior over the 3,645 setups with the model as the likelihood
    (:class:`~physlearn.inference.learned_observer.LearnedObserver`)."""

    temperature: float = option(
        1e-6,
        "likelihood scale: log p(frames | setup) = -(sum of the windows' weighted losses) / (2 temperature)",
        min=1e-9,
    )
    windows: str = option(
        "free", "which windows are scored and how they are predicted (as gradient.windows)", choices=WINDOWS
    )
    stride: int = option(5, "score every this many-th window (1: all); each costs 3,645 forward passes", min=1)
    chunk: int = option(8, "windows scored per batch of 3,645 x chunk forward passes (memory)", min=1)


@dataclass
class SegmentConfig:
    """The learned observer through perceptual noise (:class:`~physlearn.inference.segments.SegmentObserver`)."""

    sigma: float = option(
        DEFAULT_SIGMA,
        "perceptual noise (m) on each seen puck coordinate, also the likelihood's (the ideal observer's default: "
        "calibrated to people)",
        min=MIN_SIGMA,
        max=MAX_SIGMA,
    )
    segment_frames: int = option(
        DEFAULT_SEGMENT_FRAMES,
        "frames of each free-step rollout from the observed state (as the ideal observer's)",
        min=1,
    )
    seed: int = option(0, "seed of the perceptual noise", min=0, max=2**32 - 1)
    collisions: bool = option(
        True,
        "read clean two-puck collisions through the noise: each puck's velocity before and after from a line "
        "through its seen positions, the masses scored by the momentum balance (physlearn.inference.collisions)",
    )
    collision_frames: int = option(
        DEFAULT_SEGMENT_FRAMES, "collisions: the most free frames each velocity's line is fitted over", min=3
    )
    held: bool = option(
        True,
        "a segment goes on while a puck is held: the others move by the free step and are scored, the held puck as "
        "held_mass says (a wall or puck contact still ends it)",
    )
    held_mass: bool = option(
        True,
        "held: the held puck is rolled too, pulled each frame by the cursor's impulse over its mass under each "
        "setup, and scored, so holding and shaking a puck show its mass; off: it moves as seen and is not scored",
    )
    contacts: bool = option(
        True,
        "a segment goes on through contacts: a puck touching a wall or another puck is driven as seen (as a held "
        "one is), the pucks in free motion are rolled and scored, and a segment ends only where one of those touches "
        "something (a held puck is driven too, unless held and held_mass roll it)",
    )
    perceivers: int = option(
        1,
        "perceivers reading the same frames, each through its own draw of the perceptual noise (the rollouts are "
        "shared): the judgements, z and uncertainty are their means, as people's accuracy is the mean over "
        "participants; 1: one perceiver",
        min=1,
        max=64,
    )


@dataclass
class InferenceConfig:
    """Which inference, how the network takes part, and each method's settings."""

    method: str = option(
        "gradient",
        "gradient: steps on z against the recent frames' loss; observer: posterior over the 3,645 setups with the "
        "model as likelihood; segments: that posterior through perceptual noise, scored on free-step rollouts of "
        "segments as the ideal observer's; ideal: the ideal observer (the simulator as likelihood)",
        choices=METHODS,
    )
    adapt: str = option(
        "world",
        "world: the network stays frozen, only z is inferred; world+network: the network trains on the world's "
        "frames too (the dissertation's way; gradient only), reported apart",
        choices=ADAPT,
    )
    gradient: GradientConfig = option(GradientConfig(), "gradient inference")
    observer: LearnedObserverConfig = option(LearnedObserverConfig(), "the learned observer")
    segments: SegmentConfig = option(SegmentConfig(), "the learned observer through perceptual noise")
    ideal: ObserverConfig = option(ObserverConfig(), "the ideal observer")


def perceiving_learner() -> InferenceConfig:
    """The perceiving learner: the ``segments`` inference through perceptual noise ``PERCEIVING_SIGMA``, the
    learner that reads judgements at people's level (noise-free frames name every world from watching alone)."""
    return InferenceConfig(method="segments", segments=SegmentConfig(sigma=PERCEIVING_SIGMA))
