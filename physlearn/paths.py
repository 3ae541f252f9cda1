"""Where the project finds its reference data: inside the package, so a wheel, an editable install and a plain
checkout all read the same files and nothing outside the installed package is needed at run or test time.

``physlearn/reference/`` holds (shipped as package data):

- ``box2d_trajectories.json``: 15 trajectories recorded from the original Box2D (JavaScript) simulator, the
  yardstick of the pymunk port (``physlearn fidelity``; see ``docs/world.md``).
- ``world_setups.json``: the dissertation's 12 world setups ``[AB, AC, AD, BC, BD, CD, heavy]``.
- ``starting_states.json``: the dissertation's 800 start states as they shipped (all invalid, see README).
- ``bramley_strategies.json``: counts of the control strategies Bramley et al. (2018) coded from their
  participants' videos.
"""

from __future__ import annotations

from pathlib import Path

#: The package's data directory of reference files.
REFERENCE_DIR = Path(__file__).resolve().parent / "reference"

BOX2D_TRAJECTORIES = REFERENCE_DIR / "box2d_trajectories.json"
#: 60 more Box2D cases with the reference's own perturbed twins (docs/fidelity.md), first 300 frames, xz-compressed.
BOX2D_DEV_TRIALS = REFERENCE_DIR / "box2d_dev_trials.json.xz"
DISSERTATION_WORLD_SETUPS = REFERENCE_DIR / "world_setups.json"
DISSERTATION_STARTING_STATES = REFERENCE_DIR / "starting_states.json"
BRAMLEY_STRATEGIES = REFERENCE_DIR / "bramley_strategies.json"
