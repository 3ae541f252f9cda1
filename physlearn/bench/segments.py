"""``physlearn bench segments``: the perceiving learner's rollout of all 3,645 setups, setups last against batch first.

Both sides take the world's free step from one seen state under every setup, on one core: the segment observer's
:class:`~physlearn.inference.rollout.SetupRollout` (the state as (4, 2, H)), and the model's own
:meth:`~physlearn.models.relational.RelationalPredictor.free_step` on (H, 5, 22) windows, batch first, as the
observer stepped before. Each counts setup-steps per CPU-second of this thread in alternating rounds of whole
30-frame segments, and the medians are reported with their ratio. Then the judge's reading itself: one 2,700-frame
passive trial read by the judge's learner (8 perceivers; collisions, held pucks and contacts read) through the
compiled segment rollout and sums (:meth:`~physlearn.inference.rollout.SetupRollout.roll_segment`,
:func:`~physlearn.inference.segments.segment_sums`) and through the tensor code they replaced
(``SegmentObserver(reference=True)``), in alternating rounds, CPU-seconds of this thread each, with their ratio and
whether the two read the same evidence to the bit.
"""

from __future__ import annotations

import statistics
import time

import numpy as np
import torch

from physlearn.bench import print_result, print_table
from physlearn.data.windows import INPUT_FRAMES
from physlearn.inference.rollout import SetupRollout
from physlearn.judge.config import JudgeConfig
from physlearn.judge.run import build_learner
from physlearn.models.world_latent import all_latents
from physlearn.world.layout import PUCKS
from physlearn.world.setups import random_setup
from physlearn.world.start_states import sample_start
from physlearn.world.trials import TrialSpec, replay

ROUNDS = 3
SEGMENT_FRAMES = 30
TRIAL_FRAMES = 2700


def _measure(segment, seconds: float) -> float:
    """Setup-steps per CPU-second of this thread, running whole segments for ``seconds``."""
    done, start = 0, time.thread_time()
    while time.thread_time() - start < seconds:
        done += segment()
    return done / (time.thread_time() - start)


def _read_trial(learner, frames: np.ndarray, reference: bool) -> float:
    """CPU-seconds of this thread for ``learner`` to read ``frames`` afresh, by the compiled path or the reference."""
    learner.reference = reference
    learner.reset()
    start = time.thread_time()
    learner.observe(frames)
    return time.thread_time() - start


def run(args) -> int:
    seconds = args.seconds if args.seconds is not None else 2.0
    torch.set_num_threads(1)
    rng = np.random.default_rng(args.seed)
    start = sample_start(rng)
    pucks = torch.from_numpy(np.concatenate([start.pos, start.vel], axis=1)).float()
    latents = torch.from_numpy(all_latents().copy())
    config = JudgeConfig()  # the judge's default: the perceiving learner on a fresh model, as it reads trials
    learner = build_learner(config, config.perceivers)
    h, model, rollout = len(latents), learner.model, SetupRollout(latents)
    damped = torch.zeros(4, dtype=torch.bool)

    def setups_last() -> int:
        pos, vel = rollout.start(pucks)
        for _ in range(SEGMENT_FRAMES):
            pos, vel = rollout.step(pos, vel, damped)
        return h * SEGMENT_FRAMES

    def batch_first() -> int:
        window = torch.zeros(h, INPUT_FRAMES, 22)
        window[:, :, PUCKS] = pucks.reshape(-1)
        for _ in range(SEGMENT_FRAMES):
            nxt = model.free_step(window, latents, damped.expand(h, -1))
            window = torch.cat([window[:, 1:], window[:, -1:].clone()], dim=1)
            window[:, -1, PUCKS] = nxt
        return h * SEGMENT_FRAMES

    print(
        f"bench segments: one state rolled {SEGMENT_FRAMES} frames under all {h} setups, on one core; {ROUNDS} "
        f"alternating rounds of {seconds:g} CPU-seconds"
    )
    last_runs, first_runs = [], []
    with torch.no_grad():
        for _ in range(ROUNDS):
            last_runs.append(_measure(setups_last, seconds))
            first_runs.append(_measure(batch_first, seconds))
    last_rate, first_rate = statistics.median(last_runs), statistics.median(first_runs)
    frames = replay([TrialSpec(random_setup(rng), sample_start(rng), np.zeros(TRIAL_FRAMES // 5, dtype=np.int64))])
    compiled_reads, reference_reads, evidence = [], [], {}
    for _ in range(ROUNDS):
        for reference, times in ((False, compiled_reads), (True, reference_reads)):
            times.append(_read_trial(learner, frames[0][:TRIAL_FRAMES], reference))
            evidence[reference] = (learner.sq_error.tobytes(), learner.noise_dot.tobytes())
    read_seconds, reference_seconds = statistics.median(compiled_reads), statistics.median(reference_reads)
    print_table(
        ["rollout", "setup-steps per CPU-second (median)", "rounds"],
        [
            ["setups last (SetupRollout)", last_rate, ", ".join(f"{v:,.0f}" for v in last_runs)],
            ["batch first (free_step)", first_rate, ", ".join(f"{v:,.0f}" for v in first_runs)],
        ],
    )
    scored, same = learner.frames_scored, evidence[False] == evidence[True]
    print(
        f"one {TRIAL_FRAMES}-frame passive trial read by the judge's learner ({learner.config.perceivers} perceivers, "
        f"{scored} frames scored), CPU-s (median of {ROUNDS} alternating rounds): compiled {read_seconds:.2f}, "
        f"reference {reference_seconds:.2f}, ratio {reference_seconds / read_seconds:.2f}; the same evidence "
        f"to the bit: {same}"
    )
    print_result(
        {
            "bench": "segments",
            "setups_last_steps_per_s": round(last_rate, 1),
            "batch_first_steps_per_s": round(first_rate, 1),
            "ratio": round(last_rate / first_rate, 2),
            "ms_per_step_setups_last": round(1e3 * h / last_rate, 3),
            "ms_per_step_batch_first": round(1e3 * h / first_rate, 3),
            "trial_read_cpu_s": round(read_seconds, 2),
            "trial_read_reference_cpu_s": round(reference_seconds, 2),
            "trial_read_ratio": round(reference_seconds / read_seconds, 2),
            "trial_read_same_evidence": same,
            "trial_frames_scored": int(scored),
        }
    )
    return 0
