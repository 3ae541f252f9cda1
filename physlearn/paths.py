"""Where the project finds the team's shared reference material."""

from __future__ import annotations

from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
#: ``shared/`` sits beside the repository checkout (as in CI and the developers' machines).
SHARED_DIR = REPO_ROOT.parent / "shared"
REFERENCE_DIR = SHARED_DIR / "reference"
BOX2D_TRAJECTORIES = REFERENCE_DIR / "box2d_trajectories.json"
SEED_WORLD_SETUPS = REFERENCE_DIR / "world_setups.json"
SEED_STARTING_STATES = REFERENCE_DIR / "starting_states.json"
