"""``physlearn render SPEC.json --out episode.mp4|.gif [--fps N] [--index K]``: a video of a replay.

Replays one trial spec (for a list, the one at ``--index``, default 0) and draws every frame
top-down: walls, pucks A-D, the cursor as a cross and a ring around the held puck. The video
plays at ``--fps`` (default 30) in real time, keeping every ``round(60 / fps)``-th world frame.
The heavy puck is hidden information; ``--show-heavy`` draws it with a thick rim.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from physlearn.cli.numbers import number_in
from physlearn.cli.simulate import check_output_path, load_specs
from physlearn.errors import InputError
from physlearn.viz.video import DEFAULT_VIDEO_FPS, VIDEO_SUFFIXES, write_video
from physlearn.world.constants import FPS
from physlearn.world.trials import replay

#: Slower playback is a typo: a GIF frame cannot last longer than 65.535 s, and at 1 fps a frame already
#: stands for 60 world frames.
MIN_FPS = 1.0


_fps = number_in(MIN_FPS, FPS, f"in [{MIN_FPS:g}, {FPS}]")


def run(args: argparse.Namespace) -> int:
    check_output_path(args.out, VIDEO_SUFFIXES)
    specs, _ = load_specs(args.spec)
    if not 0 <= args.index < len(specs):
        raise InputError("--index", f"{args.index} is out of range: the file holds {len(specs)} spec(s)")
    spec = specs[args.index]
    frames = replay([spec])[0]
    write_video(args.out, frames, fps=args.fps, heavy=spec.setup.heavy if args.show_heavy else None)
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "render",
        help="render a trial spec's replay as an MP4 or GIF video",
        description=__doc__.split("\n\n", 1)[1],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("spec", type=Path, help="JSON file: one trial spec or a list of them")
    parser.add_argument("--out", type=Path, required=True, help="video file, .mp4 or .gif")
    parser.add_argument(
        "--fps",
        type=_fps,
        default=DEFAULT_VIDEO_FPS,
        help=f"playback frames per second (default {DEFAULT_VIDEO_FPS}, {MIN_FPS:g} to {FPS})",
    )
    parser.add_argument("--index", type=int, default=0, help="which spec of a list to render (default 0)")
    parser.add_argument(
        "--show-heavy", action="store_true", help="draw the heavy puck with a thick rim (hidden information)"
    )
    parser.set_defaults(handler=run)
