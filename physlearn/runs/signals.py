"""Clean interruption: SIGINT/SIGTERM turned into a flag a job polls (:func:`graceful_stop`), a stop recorded during
start-up (:func:`stop_on_signals`, :func:`begin_command`), saves a second signal must not cut (:func:`saving`), and
:class:`Stopped`, the one "stopped on request" of every command."""

from __future__ import annotations

import signal
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any


class Stopped(Exception):
    """A job stopped on request (SIGINT/SIGTERM) after saving what it had: the whole command ends here.

    Raised by a stage that cannot return a complete result (e.g. a data set cut short), so that no later
    stage runs on it; :func:`physlearn.cli.main.main` prints the message as one line and exits with
    :data:`physlearn.cli.main.EXIT_STOPPED`.
    """


class StopSignal(BaseException):
    """SIGINT/SIGTERM raised where the main thread is (:func:`_stop_now`), ending the command as :class:`Stopped`
    does (:func:`physlearn.cli.main.main` treats both alike).

    A :class:`BaseException`, as KeyboardInterrupt is, because a signal handler raises inside whatever code runs,
    and a library's ``except Exception`` would catch an Exception there: seen in CI, a SIGTERM during numpy's
    ``norm``, inside its ``try: int(axis) except Exception``, came out as a TypeError and a traceback.
    """


#: How often a polled :class:`StopRequested` re-installs its handlers (see there), in seconds.
REARM_INTERVAL_S = 0.5


class StopRequested:
    """Set by SIGINT/SIGTERM inside :func:`graceful_stop`; long loops poll it and checkpoint before leaving.

    Polling it also keeps its handlers installed (at most every :data:`REARM_INTERVAL_S`): Ray replaces the
    SIGTERM handler whenever it connects, which :func:`~physlearn.ray_session.init_ray` repairs, but an
    implicit connect (the first ``ray.put`` or ``.remote`` before ``init_ray``) would otherwise leave Ray's
    abort-on-SIGTERM in place for the rest of the job.
    """

    def __init__(self, handler=None) -> None:
        self.requested = False
        self.signal_name: str | None = None
        self._handler = handler
        self._armed_at = time.monotonic()

    def __bool__(self) -> bool:
        if not self.requested and self._handler is not None:
            now = time.monotonic()
            if now - self._armed_at >= REARM_INTERVAL_S:
                self._armed_at = now
                _install(self._handler)
        return self.requested


def stopped_after_checkpoint(signal_name: str | None, checkpoint: Any) -> Stopped:
    """The :class:`Stopped` a training command raises after its result line: the stderr line says what was saved."""
    by = f"by {signal_name}" if signal_name else "on a signal"
    return Stopped(f"{by}; checkpoint {checkpoint} saved; run the same command with --resume to continue")


def _install(handler) -> dict:
    """Install ``handler`` for SIGINT and SIGTERM (main thread only); returns the handlers it replaced."""
    previous = {}
    for sig in (signal.SIGINT, signal.SIGTERM):
        try:
            previous[sig] = signal.signal(sig, handler)
        except ValueError:  # not in the main thread: leave signals alone
            pass
    return previous


_saves_in_progress = 0
_interrupt_pending = False


@contextmanager
def saving() -> Iterator[None]:
    """A save that a second stop signal must not cut: the signal's KeyboardInterrupt is raised when it is done."""
    global _saves_in_progress, _interrupt_pending
    _saves_in_progress += 1
    try:
        yield
    finally:
        _saves_in_progress -= 1
    if _saves_in_progress == 0 and _interrupt_pending:
        _interrupt_pending = False
        raise KeyboardInterrupt


def _interrupt_after_saving() -> None:
    """A second stop signal: KeyboardInterrupt now, or once the save in progress is complete."""
    global _interrupt_pending
    if _saves_in_progress:
        _interrupt_pending = True
        return
    raise KeyboardInterrupt


def _interrupt(signum, frame):
    """After a stop was requested and the job saved: a further signal ends the command (exit 130)."""
    _interrupt_after_saving()


def _stop_now(signum, frame):
    """Before any job loop listens (imports, validation) or in a command without one: stop here, keep what is written.

    Every output is written whole to a temporary name and renamed (:mod:`physlearn.atomic`), so ending at any
    point leaves what was there; the CLI prints one ``stopped:`` line and exits 0, not the shell's 130 or 143.
    """
    raise StopSignal(f"by {signal.Signals(signum).name}; every file written so far is kept whole")


#: The signal the process's first handlers (:func:`stop_on_signals`) received, if any. Raising from a signal handler
#: reaches whatever code the main thread is in, and during start-up's imports that is often a library's
#: ``try: ... except Exception`` or a metadata lookup, which swallowed the Stopped or turned it into another error
#: (seen on a fresh clone: a SIGTERM during start-up then ran ``simulate`` to its end, another ended in a traceback,
#: and a wait for a Ray cluster ran its whole timeout). So until the command begins (:func:`begin_command`) a
#: signal is only recorded, and from then on it raises as well; the record also stops a job loop or a Ray wait that
#: starts after an exception was swallowed (:func:`raise_if_stopped_at_start`).
_signal_at_start: int | None = None
_command_begun = False


def _stop_at_start(signum, frame):
    global _signal_at_start
    _signal_at_start = signum
    if _command_begun:
        _stop_now(signum, frame)


def stop_on_signals() -> None:
    """Install the process's first handlers for SIGINT and SIGTERM: record the signal during start-up, and stop
    the command where it is (:func:`_stop_now`) once it has begun."""
    _install(_stop_at_start)


def raise_if_stopped_at_start() -> None:
    """:class:`Stopped` if a signal reached the process's first handlers (even where its exception was swallowed)."""
    if _signal_at_start is not None:
        raise Stopped(f"by {signal.Signals(_signal_at_start).name}; every file written so far is kept whole")


def begin_command() -> None:
    """Start-up is over: a signal recorded during it stops the command here, and a later one where it is."""
    global _command_begun
    _command_begun = True
    raise_if_stopped_at_start()


@contextmanager
def stop_at_once() -> Iterator[None]:
    """For work that saves nothing (an evaluation that prints a table): SIGINT/SIGTERM stop it where it is, with
    :class:`StopSignal` (one ``stopped:`` line, exit 0), even inside a long draw that polls no flag."""
    previous = _install(_stop_now)
    try:
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)


#: The flags of the :func:`graceful_stop` blocks now open (innermost last), for :func:`raise_if_stop_requested`.
_listening: list[StopRequested] = []


def raise_if_stop_requested(during: str) -> None:
    """:class:`Stopped` if a signal came before a wait for something outside (a Ray cluster's address) began.

    Its handler is installed only when the wait starts; a signal between the job's :func:`graceful_stop` and then
    only set the job's flag, and the wait ran its whole timeout with the command not ending (seen in a loaded CI run:
    600 s of waiting for an address nobody served, after a SIGTERM).
    """
    raise_if_stopped_at_start()
    requested = next((stop for stop in reversed(_listening) if stop.requested), None)
    if requested is not None:
        raise Stopped(f"by {requested.signal_name} {during}")


@contextmanager
def graceful_stop() -> Iterator[StopRequested]:
    """Turn Ctrl-C and SIGTERM into a flag, so a job can write a last checkpoint and exit cleanly.

    A second signal while stopping raises KeyboardInterrupt as usual, also after the block (the job saved, and is
    ending: exit 130, never the shell's 143 of a default handler put back). ``ray.init`` replaces the SIGTERM
    handler; :func:`physlearn.ray_session.init_ray` puts this one back after it, and polling the flag
    re-installs it (see :class:`StopRequested`).
    """
    stop = StopRequested()
    if _signal_at_start is not None:  # received (and perhaps swallowed) before this job listened
        stop.requested = True
        stop.signal_name = signal.Signals(_signal_at_start).name

    def handler(signum, frame):
        if stop.requested:
            _interrupt_after_saving()
            return
        stop.requested = True
        stop.signal_name = signal.Signals(signum).name

    previous = _install(handler)
    if previous:
        stop._handler = handler
    _listening.append(stop)
    try:
        yield stop
    finally:
        _listening.remove(stop)
        for sig, old in previous.items():
            signal.signal(sig, _interrupt if stop.requested else old)
