"""The driver of a ``ray job submit`` job: knowing it is one, and surviving its working dir being unpacked again.

Kept free of Ray and torch imports, so the ``physlearn`` process can ask at its start at no cost.
"""

from __future__ import annotations

import os

#: Set by Ray's job supervisor in the environment of every ``ray job submit`` entrypoint (its runtime env and
#: metadata, as JSON); a driver started any other way, even one joining a cluster, does not have it.
SUBMITTED_JOB_ENV = "RAY_JOB_CONFIG_JSON_ENV_VAR"


def in_submitted_job() -> bool:
    """True when this process is the driver of a ``ray job submit`` job, whose working dir Ray deletes later."""
    return SUBMITTED_JOB_ENV in os.environ


def survive_a_vanishing_working_dir() -> None:
    """Under ``ray job submit``, read now what later code would read from the current directory.

    Ray may unpack the job's working dir again while the driver runs, and the driver's current directory then no
    longer exists. torch's dynamo config calls ``os.getcwd()`` once, when it is first imported, which the first
    optimizer does; there it raised FileNotFoundError (naming no file) in a fresh two-node cluster's first job.
    Imported here, at the driver's start, it reads a directory that exists.
    """
    if in_submitted_job():
        import torch._dynamo  # noqa: F401 - imported for its config's os.getcwd() at import
