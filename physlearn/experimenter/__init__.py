"""The experimenter: an RQN that learns across worlds to experiment on the hidden properties (docs/experimenter.md)."""

from physlearn.experimenter.policy import load_policy

__all__ = ["load_policy"]
