"""The observer's settings: how long it trusts a simulation, and how precisely it sees."""

from __future__ import annotations

from dataclasses import dataclass

from physlearn.config import option
from physlearn.errors import InputError

#: Default perceptual noise (metres per coordinate per frame), calibrated so that one passive 1,800-frame trial
#: gives the observer about passive people's force accuracy, 61% (README, "The ideal observer";
#: ``python -m physlearn.observer.calibrate``). Large because the observer integrates every frame at 60 fps:
#: it stands in for all of a person's limits, not for visual acuity alone.
DEFAULT_SIGMA = 1.5
#: The range of sigma (m): below it the likelihood's 1 / sigma^2 overflows for any error; above it (the arena is 6 m
#: wide) every setup is equally likely, and at 1e308 sigma^2 is infinite and the posterior NaN.
MIN_SIGMA = 1e-6
MAX_SIGMA = 1000.0
#: Default segment length (frames); see ``ObserverConfig.segment_frames``.
DEFAULT_SEGMENT_FRAMES = 30


@dataclass
class ObserverConfig:
    """How the ideal observer turns a trial's frames into a posterior over setups.

    ``segment_frames`` (K): every K frames the replay restarts from the observed state. 30 frames
    (0.5 s) because (a) it is below the 52-frame median horizon over which this simulator and the
    reference Box2D engine agree within 5 cm, so the true setup still fits frames made by another engine;
    (b) it is a whole number of 5-frame actions, so an incremental posterior restarts on action
    boundaries; (c) it keeps the observer's forward predictions short, as a person's are, instead of
    letting chaos between wrong hypotheses do the discriminating.

    ``sigma``: the standard deviation (m) of the Gaussian noise with which the observer sees each puck
    coordinate in each frame, and the noise its likelihood assumes (an ideal observer knows its own
    noise). Without noise one free-flight frame identifies the setup; sigma is calibrated to people.

    ``perception_noise``: the frames given are the world's exact states (as simulations and data sets
    hold them); the observer sees their puck positions through noise of ``sigma``, drawn from ``seed``.
    Replays start from the frames as given (the observer's running estimate of where the pucks are), and
    only the seen positions they are scored against carry the noise. Turn it off for frames that already
    carry noise.
    """

    segment_frames: int = option(DEFAULT_SEGMENT_FRAMES, "frames between restarts from the observed state (K)", min=1)
    sigma: float = option(
        DEFAULT_SIGMA,
        "perceptual noise (m) per puck coordinate per frame, also the likelihood's",
        min=MIN_SIGMA,
        max=MAX_SIGMA,
    )
    perception_noise: bool = option(True, "add noise of sigma to the seen puck positions (false: frames already noisy)")
    seed: int = option(0, "seed of the perceptual noise")

    def validate(self) -> None:

        if self.segment_frames < 1:
            raise InputError("segment_frames", f"must be at least 1, got {self.segment_frames}")
        if not MIN_SIGMA <= self.sigma <= MAX_SIGMA:  # NaN fails both
            raise InputError("sigma", f"must be in [{MIN_SIGMA:g}, {MAX_SIGMA:g}] metres, got {self.sigma}")
