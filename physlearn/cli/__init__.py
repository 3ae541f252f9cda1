"""The ``physlearn`` command line."""
