"""Where a learner computes (``device: auto | cpu | cuda``) and how many threads its process gives torch.

Only the learners (the predictor's, online and in pre-training, and the RQN's) use a device; rollout
workers always act on the CPU, so weights are published as CPU tensors and checkpoints are written
from CPU copies and read with ``map_location="cpu"`` (:func:`physlearn.runs.load_checkpoint`), which
makes them load on either device.

``auto`` takes the GPU when torch sees one and the CPU otherwise, so the same config runs on a laptop,
in CI and on a GPU node. ``cuda`` without a visible GPU is bad input (one line, exit 2), not a
silent fall-back: a run that asked for the GPU should not quietly take ten times longer.
"""

from __future__ import annotations

from typing import Any

import torch

from physlearn.config import option
from physlearn.errors import InputError

#: The values of every ``device`` config key.
DEVICES = ("auto", "cpu", "cuda")
#: More torch threads than this in one learner process is a typo, not a machine.
MAX_LEARNER_THREADS = 256


def device_option(
    default: str = "auto",
    doc: str = "where this process's learners compute: auto (the GPU if torch sees one), cpu or cuda; workers use "
    "the CPU",
) -> Any:
    """A run config's ``device`` field: where the learners of the run's process compute (the run's, not one part's)."""
    return option(default, doc, choices=DEVICES)


def threads_option(default: int = 1, doc: str = "torch threads of the learner process (torch.set_num_threads)") -> Any:
    """A run config's ``threads`` field: the torch threads of the learner process (:func:`set_learner_threads`)."""
    return option(default, doc, min=1, max=MAX_LEARNER_THREADS)


def resolve_device(name: str, field: str = "device") -> torch.device:
    """The torch device ``name`` (one of :data:`DEVICES`) stands for on this machine."""
    if name not in DEVICES:
        raise InputError(field, f"{name!r} is not one of {', '.join(DEVICES)}")
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if name == "cuda" and not torch.cuda.is_available():
        raise InputError(field, "cuda asked for, but torch sees no GPU here (torch.cuda.is_available() is false)")
    return torch.device(name)


def set_learner_threads(threads: int) -> None:
    """Give torch ``threads`` intra-op threads in this (the learner's) process.

    On a CPU learner these threads run the LSTM's matrix products; they compete with the rollout
    workers for the machine's cores, so more is not always faster (the README's Speed section).
    """
    torch.set_num_threads(int(threads))


def cpu_copy(state: dict) -> dict:
    """A state dict (or nested dict of them, e.g. an optimiser's) with every tensor as a detached CPU copy."""
    out = {}
    for key, value in state.items():
        if isinstance(value, torch.Tensor):
            out[key] = value.detach().to("cpu", copy=True)
        elif isinstance(value, dict):
            out[key] = cpu_copy(value)
        elif isinstance(value, list):
            out[key] = [cpu_copy(v) if isinstance(v, dict) else v for v in value]
        else:
            out[key] = value
    return out


def ray_gpu_request(name: str, share: float = 1.0, field: str = "device") -> dict[str, float]:
    """Ray resources for a task or actor whose learner runs on device ``name``: ``{"num_gpus": share}`` or ``{}``.

    Ray only gives a process a GPU (``CUDA_VISIBLE_DEVICES``) that asks for one, so a learner that will use
    the GPU must ask when it is scheduled, on the driver: ``cuda`` always asks (and is bad input on a cluster
    without GPUs, where the task would wait forever), ``auto`` asks where the cluster has GPUs, ``cpu`` never.
    ``share`` below 1 lets that many learners share one GPU (comparison units running side by side).
    """
    # ray is imported here, not at the top: this module is imported by every config, and only callers that
    # schedule Ray work need it (the project's pattern for keeping `physlearn --help` fast).
    import ray

    if name not in DEVICES:
        raise InputError(field, f"{name!r} is not one of {', '.join(DEVICES)}")
    if name == "cpu":
        return {}
    has_gpus = ray.cluster_resources().get("GPU", 0) > 0
    if name == "cuda" and not has_gpus:
        raise InputError(field, "cuda asked for, but the Ray cluster has no GPU")
    return {"num_gpus": share} if has_gpus else {}
