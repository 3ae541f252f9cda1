"""physlearn: learning the physics of a pucks microworld through curious interaction."""

__version__ = "0.1.0"
