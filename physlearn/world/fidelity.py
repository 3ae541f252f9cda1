"""Agreement with the reference Box2D simulator's trajectories (docs/fidelity.md).

A case's *horizon* is the number of frames for which every puck of the replay stays within 5 cm of the
reference. A case made with a perturbed twin (the reference itself run again from starts moved by up to
1e-4 m, ``perturbed_frames``) also has the reference's own horizon, its *limit*: collisions are chaotic, so no
re-implementation can be expected to agree for longer than the original agrees with itself.
"""

from __future__ import annotations

import statistics
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from physlearn.errors import InputError
from physlearn.userfiles import read_json
from physlearn.world.layout import HELD, POS, puck_view
from physlearn.world.trials import TrialSpec, replay

#: A puck further than this from the reference ends the agreement.
AGREEMENT_TOLERANCE = 0.05


@dataclass(frozen=True)
class CaseAgreement:
    case_id: object
    kind: str
    horizon: int
    n_frames: int
    same_holds: bool
    first_grab_frame: int | None
    reference_first_grab_frame: int | None
    #: The reference's horizon against its own perturbed twin, when the case has one.
    limit: int | None = None


def agreement_horizon(frames: np.ndarray, reference: np.ndarray, tolerance: float = AGREEMENT_TOLERANCE) -> int:
    """Frames until any puck is more than ``tolerance`` from the reference (all frames if never)."""
    error = np.linalg.norm(puck_view(frames)[..., POS] - puck_view(reference)[..., POS], axis=-1).max(axis=-1)
    beyond = np.nonzero(error > tolerance)[0]
    return int(beyond[0]) if len(beyond) else len(frames)


def _first_grab(frames: np.ndarray) -> int | None:
    held = np.nonzero(frames[:, HELD].any(axis=-1))[0]
    return int(held[0]) if len(held) else None


def compare_cases(cases: Sequence[dict]) -> list[CaseAgreement]:
    """Replay reference cases in one batch and measure each one's agreement."""
    specs = [TrialSpec.parse(case, f"case[{k}]") for k, case in enumerate(cases)]
    results = []
    for case, frames in zip(cases, replay(specs)):
        reference = np.asarray(case["frames"], dtype=float)
        horizon = agreement_horizon(frames, reference)
        same_holds = bool(np.array_equal(frames[:horizon, HELD], reference[:horizon, HELD]))
        twin = case.get("perturbed_frames")
        limit = None if twin is None else agreement_horizon(np.asarray(twin, dtype=float), reference)
        results.append(
            CaseAgreement(
                case.get("id"),
                case.get("kind", ""),
                horizon,
                len(reference),
                same_holds,
                _first_grab(frames),
                _first_grab(reference),
                limit,
            )
        )
    return results


#: The case kinds of the reference sets: nobody plays, random actions, a scripted grab-drag-let-go.
KINDS = ("passive", "random", "grab")


def summarize(results: Sequence[CaseAgreement]) -> dict:
    """Medians overall and per kind, of our horizon and of the reference's own limit, and first-grab agreement.

    ``ratio`` is the median horizon over the median limit, both over the cases with a perturbed twin (None
    without any). Grab agreement counts the grab cases (those where the reference grabs) whose first grab is on
    the same frame as the reference's, overall and among those whose reference grab falls within the horizon
    (the same puck is then held: holds are compared frame by frame within the horizon).
    """

    def medians(selected: Sequence[CaseAgreement]) -> dict:
        twinned = [r for r in selected if r.limit is not None]
        out = {
            "cases": len(selected),
            "median_horizon": statistics.median(r.horizon for r in selected) if selected else None,
            "cases_with_limit": len(twinned),
            "median_limit": statistics.median(r.limit for r in twinned) if twinned else None,
            "ratio": None,
        }
        if twinned:  # over the same cases, so that the ratio compares like with like
            out["ratio"] = round(statistics.median(r.horizon for r in twinned) / out["median_limit"], 3)
        return out

    summary = {"all": medians(results)}
    for kind in KINDS:
        summary[kind] = medians([r for r in results if r.kind == kind])
    grabs = [r for r in results if r.kind == "grab" and r.reference_first_grab_frame is not None]
    early = [r for r in grabs if r.reference_first_grab_frame < r.horizon]
    summary["grab_cases"] = len(grabs)
    summary["grab_cases_same_first_grab"] = sum(r.first_grab_frame == r.reference_first_grab_frame for r in grabs)
    summary["grabs_within_horizon"] = len(early)
    summary["grabs_within_horizon_same"] = sum(r.first_grab_frame == r.reference_first_grab_frame for r in early)
    summary["same_holds"] = sum(r.same_holds for r in results)
    return summary


def load_reference_cases(path: str | Path) -> list[dict]:
    """Reference cases from a JSON file (``.json.xz``: xz-compressed), each with setup, start, actions and frames,
    and optionally ``perturbed_frames`` of the same length (the reference's perturbed twin)."""
    data = read_json(path, "reference file")
    if not isinstance(data, list) or not all(isinstance(c, dict) and "frames" in c for c in data):
        raise InputError(str(path), "must hold a list of reference cases with setup, start, actions and frames")
    for k, case in enumerate(data):
        twin = case.get("perturbed_frames")
        if twin is not None and (not isinstance(twin, list) or len(twin) != len(case["frames"])):
            raise InputError(f"{path}: case[{k}].perturbed_frames", "must be a list of frames as long as frames")
    return data
