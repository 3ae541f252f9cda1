"""Evaluation: test losses, baselines and open-loop rollouts."""
