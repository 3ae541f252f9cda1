"""Runnable examples of using physlearn from other libraries (``python -m physlearn.examples.NAME``)."""
