"""Replay memory for the agent: each observation stored once, states are indices into it."""

from physlearn.replay.buffer import FrameReplay

__all__ = ["FrameReplay"]
