"""Experiments that answer the mission's question, and the main job."""
