"""The experimenter: an RQN that learns across worlds to experiment on the hidden properties (docs/experimenter.md)."""
