"""The comparison's video stage: the curious agent of one finished unit playing in its world."""

from __future__ import annotations

from pathlib import Path

from physlearn.agents.rqn import RQNActor
from physlearn.envs.episodes import record_frames
from physlearn.runs import load_checkpoint
from physlearn.training.active import ActiveConfig
from physlearn.viz.video import write_video

#: The agent plays near-greedily on camera: a little exploration keeps a stuck policy from filling the video.
VIDEO_EPSILON = 0.05


def record_video(unit: ActiveConfig, actions: int, path: Path) -> Path | None:
    """A video of the unit's trained agent playing ``actions`` actions in its world (``None``: nothing to show).

    The unit's final checkpoint is read from its directory on the driver, where the units stage filed it; the
    episode is played by the one episode engine (:func:`physlearn.envs.episodes.record_frames`).
    """
    checkpoint = Path(unit.run_dir) / "checkpoints" / "latest.pt"
    if actions <= 0 or not checkpoint.exists():
        return None
    tensors, _ = load_checkpoint(checkpoint)
    actor = RQNActor(unit.rqn.agent.hidden, seed=unit.seed)
    if "learner" in tensors:
        actor.network.load_state_dict(tensors["learner"]["network"])
    frames = record_frames(actor, unit.setup, None, actions, VIDEO_EPSILON, unit.seed)
    return write_video(path, frames, heavy=None)
