"""The method table's old home: the table is :mod:`physlearn.methods`; these names stay for callers."""

from physlearn.methods import METHOD_SPECS, METHODS, PLAY_AND_LEARN, PLAY_ONLY, PLAYER_POLICY, MethodSpec, Phase

__all__ = ["METHODS", "METHOD_SPECS", "PLAYER_POLICY", "PLAY_AND_LEARN", "PLAY_ONLY", "MethodSpec", "Phase"]
