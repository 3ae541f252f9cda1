"""``physlearn fidelity``: how long the pymunk port agrees with the reference Box2D trajectories."""

from __future__ import annotations

import json

from physlearn.paths import BOX2D_DEV_TRIALS, BOX2D_TRAJECTORIES
from physlearn.world.fidelity import AGREEMENT_TOLERANCE, KINDS, compare_cases, load_reference_cases, summarize


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "fidelity",
        help="replay the reference Box2D cases and report the agreement horizon beside the reference's own limit",
        description=(
            "Replays every case of the reference trajectories and prints, per case and as medians (overall and per "
            f"kind), the agreement horizon (frames until any puck is more than {AGREEMENT_TOLERANCE * 100:g} cm from "
            "the reference), whether the same puck is held at the same frames until then, the frame of the first "
            "grab, and, for cases with a perturbed twin, the reference's own horizon against it (its chaos limit). "
            "The last line is the summary as JSON."
        ),
    )
    parser.add_argument(
        "--reference",
        action="append",
        help=(
            "reference cases JSON, .json.xz for xz-compressed; may be given more than once (default: the 15 public "
            f"cases {BOX2D_TRAJECTORIES.name} and the 60 development cases {BOX2D_DEV_TRIALS.name})"
        ),
    )
    parser.set_defaults(handler=_run)


def _cell(value) -> str:
    return "-" if value is None else f"{value:g}"


def _run(args) -> int:
    paths = args.reference or [str(BOX2D_TRAJECTORIES), str(BOX2D_DEV_TRIALS)]
    cases = [case for path in paths for case in load_reference_cases(path)]
    results = compare_cases(cases)
    print(f"{'case':>6} {'kind':>8} {'horizon':>8} {'limit':>6} {'same holds':>10} {'grab (ours/ref)':>16}")
    for r in results:
        grab = (
            f"{r.first_grab_frame}/{r.reference_first_grab_frame}"
            if (r.first_grab_frame, r.reference_first_grab_frame) != (None, None)
            else "-"
        )
        print(
            f"{r.case_id!s:>6} {r.kind:>8} {r.horizon:>8} {_cell(r.limit):>6} {'yes' if r.same_holds else 'NO':>10} "
            f"{grab:>16}"
        )
    summary = summarize(results)
    for group in ("all", *KINDS):
        s = summary[group]
        if s["cases"]:
            print(
                f"{group:>8}: median horizon {_cell(s['median_horizon'])} frames over {s['cases']} cases; "
                f"the reference's own limit (1e-4 m perturbation) {_cell(s['median_limit'])}"
            )
    print(
        f"median horizon / median limit over the {summary['all']['cases_with_limit']} cases with a perturbed twin: "
        f"{_cell(summary['all']['ratio'])}"
    )
    print(
        f"first grab on the reference's frame: {summary['grab_cases_same_first_grab']}/{summary['grab_cases']} grab "
        f"cases; {summary['grabs_within_horizon_same']}/{summary['grabs_within_horizon']} of those whose grab falls "
        "within the horizon"
    )
    summary["horizons"] = [r.horizon for r in results]
    summary["limits"] = [r.limit for r in results]
    print(json.dumps(summary))
    return 0
