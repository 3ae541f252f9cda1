"""Joining or starting Ray, and mapping a function over items as Ray tasks with a bounded number in flight.

One place decides how physlearn reaches Ray, so every command behaves the same under ``ray job submit`` (join the
running cluster, whose workers' logs must reach ``ray job logs``) and on a laptop (a private local runtime whose
worker logs stay out of the progress bars).

**Private unless told to join.** Without an address (``--set ...address=``, ``RAY_ADDRESS``, or a submitted job's
``RAY_JOB_ID``) a command starts its own runtime with ``address="local"``, even when a ``ray start`` cluster runs on
the machine: plain ``ray.init()`` would join that cluster, refuse the CPU count, and mix the job's tasks with
another's. To use such a cluster, give its address.

**A bounded wait.** Before joining a ``host:port`` address the driver checks, for at most
:data:`CONNECT_TIMEOUT_S` (``PHYSLEARN_RAY_CONNECT_TIMEOUT_S`` to change it), that something listens there; an
unreachable address is one line and exit 2 instead of ``ray.init`` waiting for ever with the signals held. A
SIGINT/SIGTERM during that wait stops the command at once (:class:`~physlearn.runs.Stopped`), and callers start Ray
before they write anything, so a failed start leaves nothing behind.

**The workers run this command's code.** Ray puts the driver's working directory first on every worker's
``sys.path``, so a command started inside another checkout (``cd A && B/.venv/bin/physlearn ...``) would run B's
physlearn in the driver and A's in the workers. Once Ray is up, one task asks a worker where it imports physlearn
from (:func:`check_workers_import_this_physlearn`); another package is one line and exit 2.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import signal
import socket
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Any, TypeVar

import ray

from physlearn.jobs import SUBMITTED_JOB_ENV, in_submitted_job  # noqa: F401 - their home was here

T = TypeVar("T")

#: How long a driver waits for a cluster's address to answer before refusing it (seconds).
CONNECT_TIMEOUT_S = 15.0
CONNECT_TIMEOUT_ENV = "PHYSLEARN_RAY_CONNECT_TIMEOUT_S"


def joining_cluster(address: str = "") -> bool:
    """True when this process should join an existing Ray cluster rather than start its own runtime."""
    return bool(address or os.environ.get("RAY_ADDRESS") or os.environ.get("RAY_JOB_ID"))


def init_ray(num_cpus: int = 2, address: str = "") -> str:
    """Start or join Ray; returns "existing", "cluster" or "local".

    Under ``ray job submit`` (RAY_ADDRESS or RAY_JOB_ID set) or with ``address`` given, join that cluster and
    forward worker logs to the driver; otherwise start a local runtime on ``num_cpus`` CPUs.
    """
    if ray.is_initialized():
        return "existing"
    target = address or os.environ.get("RAY_ADDRESS", "")
    if joining_cluster(address) and target:
        wait_for_address(target, "address" if address else "RAY_ADDRESS")
    handlers = _job_stop_handlers()
    # A stop signal arriving while ray.init runs would meet Ray's handlers (Python's sys.exit, then the core
    # worker's abort): hold it until the job's handlers are back. Threads Ray starts meanwhile keep it blocked,
    # so the signal is delivered to this (main) thread, whose handler sets the stop flag.
    held = signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS) if handlers else None
    try:
        if joining_cluster(address):
            ray.init(address=address or "auto", log_to_driver=True)
            mode = "cluster"
        else:
            # address="local": a private runtime, never a `ray start` cluster of this machine (see the module
            # docstring).
            ray.init(
                address="local",
                num_cpus=num_cpus,
                include_dashboard=False,
                log_to_driver=False,
                configure_logging=False,
            )
            mode = "local"
    finally:
        _reinstall(handlers)
        if held is not None:
            signal.pthread_sigmask(signal.SIG_SETMASK, held)
    check_workers_import_this_physlearn()
    return mode


#: How long the driver waits for a worker to say where it imports physlearn from (a cluster starts one on demand).
PACKAGE_CHECK_TIMEOUT_S = 120.0


def check_workers_import_this_physlearn() -> None:
    """Refuse (shut Ray down, :class:`~physlearn.errors.InputError`) a session whose workers import another physlearn.

    Ray puts the driver's working directory, and its script's directory, before everything else on each worker's
    ``sys.path``; no ``runtime_env`` option goes before them (``env_vars`` PYTHONPATH and a
    ``worker_process_setup_hook`` both end up behind: tried with Ray 2.61), so this cannot be fixed from here, only
    caught before any work. One task asks a worker; it takes a CPU as the job's tasks do, so it runs where they can
    (a cluster's head may offer none, and must then start no worker); differing paths are then compared by content, so
    cluster nodes that install the same code at different paths (each node unpacks ``ray job submit``'s working dir
    in its own temp dir) pass. A worker that gives no answer in :data:`PACKAGE_CHECK_TIMEOUT_S` leaves it unchecked.
    """
    from physlearn.errors import InputError

    probe = _physlearn_probe()
    task = ray.remote(num_cpus=1)(probe)
    driver = probe(False)
    try:
        worker = ray.get(task.remote(False), timeout=PACKAGE_CHECK_TIMEOUT_S)
        if worker == driver:
            return
        worker, worker_code = ray.get(task.remote(True), timeout=PACKAGE_CHECK_TIMEOUT_S)
    except ray.exceptions.GetTimeoutError:
        return
    if worker_code is not None and worker_code == probe(True)[1]:
        return
    ray.shutdown()
    holder = str(Path(worker).parents[1]) if worker else "Ray workers"
    raise InputError(
        holder,
        f"Ray's workers would import the physlearn here ({worker or 'none found'}), not this command's ({driver}): "
        "Ray puts the working directory first on the workers' path; run the command from another directory",
    )


def _physlearn_probe() -> Callable[[bool], Any]:
    """Where ``import physlearn`` loads from (found, not imported), with the sha256 of that package's ``.py`` files
    (relative path and bytes) when asked: the two sides of :func:`check_workers_import_this_physlearn`.

    Nested, so Ray ships its code by value: a module-level function would be sent by reference and unpickled on
    the worker by importing ``physlearn.ray_session`` from the very package being checked.
    """

    def probe(with_fingerprint: bool) -> Any:
        spec = importlib.util.find_spec("physlearn")
        origin = os.path.realpath(spec.origin) if spec is not None and spec.origin else None
        if not with_fingerprint:
            return origin
        if origin is None:
            return origin, None
        root = Path(origin).parent
        digest = hashlib.sha256()
        for path in sorted(root.rglob("*.py")):
            digest.update(path.relative_to(root).as_posix().encode() + b"\0" + path.read_bytes() + b"\0")
        return origin, digest.hexdigest()

    return probe


def _host_port(address: str) -> tuple[str, int] | None:
    """The (host, port) of a ``host:port`` or ``ray://host:port`` address; None for ``auto`` or another URL."""
    text = address.removeprefix("ray://")
    host, sep, port = text.rpartition(":")
    if not sep or not host or "/" in text or not port.isdigit():
        return None
    return host.strip("[]"), int(port)


def wait_for_address(address: str, where: str) -> None:
    """Wait (bounded, signals honoured) until something listens at ``address``; else an InputError naming it."""
    from physlearn.errors import InputError
    from physlearn.runs import Stopped, raise_if_stop_requested

    target = _host_port(address)
    if target is None:
        return
    try:
        timeout = float(os.environ.get(CONNECT_TIMEOUT_ENV, CONNECT_TIMEOUT_S))
    except ValueError:
        raise InputError(CONNECT_TIMEOUT_ENV, "must be a number of seconds") from None
    handlers = _job_stop_handlers()

    def stop_waiting(signum, frame):
        if signum in handlers:
            handlers[signum](signum, frame)  # the job's flag (a second signal raises KeyboardInterrupt there)
        raise Stopped(f"by {signal.Signals(signum).name} while waiting for the Ray cluster at {address}")

    if handlers:
        for sig in STOP_SIGNALS:
            signal.signal(sig, stop_waiting)
    deadline = time.monotonic() + timeout
    try:
        raise_if_stop_requested(f"while waiting for the Ray cluster at {address}")
        while True:
            try:
                socket.create_connection(target, timeout=min(1.0, timeout)).close()
                return
            except OSError:
                if time.monotonic() >= deadline:
                    break
                time.sleep(0.2)
    finally:
        _reinstall(handlers)
    raise InputError(
        f"{where} {address}",
        f"no Ray cluster answers there (waited {timeout:g} s; {CONNECT_TIMEOUT_ENV} changes it): start it, "
        "or give another address",
    )


#: The signals a job turns into a clean stop (see :func:`physlearn.runs.graceful_stop`).
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


def _job_stop_handlers() -> dict[int, Any]:
    """The SIGINT/SIGTERM handlers this job installed itself (Python callables other than Python's own default).

    ``ray.init`` installs its own SIGTERM handlers (Python's ``sys.exit`` and, at the OS level, the core worker's
    failure handler, which aborts with exit 134), which would turn a scheduler's or ``ray job stop``'s SIGTERM
    into an abort without a last checkpoint; the job's handlers are put back after it (``signal.signal``
    re-installs the OS-level handler too).
    """
    if threading.current_thread() is not threading.main_thread():
        return {}
    handlers = {}
    for sig in STOP_SIGNALS:
        handler = signal.getsignal(sig)
        if callable(handler) and handler is not signal.default_int_handler:
            handlers[sig] = handler
    return handlers


def _reinstall(handlers: dict[int, Any]) -> None:
    for sig, handler in handlers.items():
        signal.signal(sig, handler)


def bounded_map(
    fn: Callable[[T], Any],
    items: Iterable[T],
    max_in_flight: int,
    stop: Callable[[], bool] | None = None,
    **remote_options: Any,
) -> Iterator[Any]:
    """Run ``fn(item)`` as Ray tasks, at most ``max_in_flight`` at once; yield results as they finish.

    Bounding the tasks in flight keeps the object store small when each result is large (a data shard, a unit's
    checkpoint). With ``stop`` given, no new task starts once it returns True; tasks already running are waited for
    and their results still yielded, so nothing finished is lost. ``remote_options`` go to ``ray.remote``
    (``num_cpus`` defaults to 1).
    """
    remote_options.setdefault("num_cpus", 1)
    task = ray.remote(**remote_options)(fn)
    queue = iter(items)
    running: list = []
    exhausted = False
    while True:
        while not exhausted and len(running) < max_in_flight and not (stop and stop()):
            item = next(queue, _END)
            if item is _END:
                exhausted = True
                break
            running.append(task.remote(item))
        if not running:
            return
        done, running = ray.wait(running, num_returns=1)
        yield ray.get(done[0])


_END = object()


def map_tasks(fn: Callable[[T], Any], items: Iterable[T], parallel: int, stop: Callable[[], bool] | None = None):
    """``fn(item)`` for every item: one by one in this process when ``parallel`` <= 1, otherwise as Ray tasks of a
    local runtime with ``parallel`` CPUs, at most ``parallel`` in flight (:func:`bounded_map`, whose ``stop`` this
    passes on). The same function runs either way, so the two give the same results; Ray's come in the order they
    finish."""
    if parallel <= 1:
        for item in items:
            if stop and stop():
                return
            yield fn(item)
        return
    init_ray(num_cpus=parallel)
    yield from bounded_map(fn, items, parallel, stop=stop)
