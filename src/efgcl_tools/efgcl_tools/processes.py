"""Every process a tool, test or benchmark starts is stopped on every path out.

``start`` runs a command in a session of its own (so a terminal's Ctrl-C reaches the tool, which stops
its children in order) and remembers it; ``stop`` ends processes with SIGINT, then SIGKILL to the whole
session after a grace period; ``stop_all`` ends whatever is still running, and runs at interpreter
exit, including the ``sys.exit`` that ``exit_on_sigterm`` turns SIGTERM into. What is left to the OS is a
SIGKILL of the tool itself. ``sigterm_ends_with_its_code`` makes such a tool's ``main`` end with 143. Before
this, an error mid-trial, a SIGTERM or a timeout left campaign recorders, bridges and policy nodes running with
parent PID 1.

The stop signals are held back while a child is started, polled or waited for (``stop_signals_held``): Python runs
a signal's handler at its next bytecode, and a handler that raised between ``Popen``'s acquiring its wait lock and
the ``try`` that releases it left the lock held, so the ``wait`` of the stop that followed blocked for ever (a
campaign SIGTERMed mid-trial hung in ``_kill_session``, its policy node a zombie, CI's test waiting on it).
"""

from __future__ import annotations

import atexit
import contextlib
import functools
import os
import signal
import subprocess
import threading
import time
from typing import Callable, Iterable, List, Optional

_started: List[subprocess.Popen] = []


def stop_signal_for_children() -> None:
    """A process started with SIGINT ignored (a background job of a non-interactive shell: `cmd &` in a CI script)
    passes SIG_IGN on to every child it starts, and Python keeps it: such a child ignores the SIGINT that ``stop``
    sends (seen: a `train` ran on after it, until killed). A handler here instead is SIG_DFL in each child after
    its exec. (A process that ignores SIGINT is in no terminal's foreground: no user's Ctrl-C is lost.)"""
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN and threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, _on_sigint)


_holding = 0  # > 0 while the main thread is inside stop_signals_held
_held: Optional[BaseException] = None  # the exit a stop signal asked for meanwhile


def _exit_or_hold(exc: BaseException) -> None:
    global _held
    if _holding:
        _held = _held or exc
        return
    raise exc


def _on_sigint(_signum, _frame) -> None:
    _exit_or_hold(KeyboardInterrupt())


@contextlib.contextmanager
def stop_signals_held():
    """The exit a SIGINT or SIGTERM asks for inside the block is raised when the block ends, not inside it (Python
    runs handlers in the main thread only; elsewhere this does nothing)."""
    global _holding, _held
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _holding += 1
    try:
        yield
    finally:
        _holding -= 1
        if not _holding and _held is not None:
            exc, _held = _held, None
            raise exc


def start(cmd: List[str], **popen_kwargs) -> subprocess.Popen:
    stop_signal_for_children()
    with stop_signals_held():  # started and remembered, or neither: no child the stop would not know of
        proc = subprocess.Popen(cmd, start_new_session=True, **popen_kwargs)
        _started.append(proc)
    return proc


def poll(proc: subprocess.Popen) -> Optional[int]:
    """``proc.poll()`` with the stop signals held (the module doc says why)."""
    with stop_signals_held():
        return proc.poll()


def wait(proc: subprocess.Popen, timeout: Optional[float] = None) -> int:
    """``proc.wait(timeout)`` as short polls with the stop signals held in each: a stop signal is handled between
    them, and never inside Popen's lock."""
    deadline = None if timeout is None else time.monotonic() + timeout
    while (code := poll(proc)) is None:
        if deadline is not None and time.monotonic() >= deadline:
            raise subprocess.TimeoutExpired(proc.args, timeout)
        time.sleep(0.01)
    return code


def _kill_session(proc: subprocess.Popen) -> None:
    try:
        os.killpg(proc.pid, signal.SIGKILL)  # the process and anything it started in its session
    except (ProcessLookupError, PermissionError):
        pass
    try:
        wait(proc, 30.0)
    except subprocess.TimeoutExpired:
        pass  # SIGKILLed; a wait lock some other handler left taken must not hold the tool's exit for ever


def stop(procs: Iterable[subprocess.Popen], sig: int = signal.SIGINT, timeout: float = 15.0) -> None:
    """``sig`` to each, in the order given, then wait; SIGKILL (to its session) past ``timeout`` s."""
    for proc in procs:
        if poll(proc) is None:
            try:
                with stop_signals_held():  # send_signal polls first
                    proc.send_signal(sig)
                wait(proc, timeout)
            except subprocess.TimeoutExpired:
                _kill_session(proc)
            except ProcessLookupError:
                pass
        if proc in _started:
            _started.remove(proc)


def stop_all(timeout: float = 10.0) -> None:
    """Every process started here and still running, the last started first."""
    stop(list(reversed(_started)), timeout=timeout)


def running() -> List[subprocess.Popen]:
    return [p for p in _started if poll(p) is None]


SIGTERM_EXIT = 128 + signal.SIGTERM  # a shell's code for a process SIGTERM ended
_sigterm_received = False


def _exit_on_sigterm(_signum, _frame) -> None:
    global _sigterm_received
    _sigterm_received = True
    _exit_or_hold(SystemExit(SIGTERM_EXIT))


def exit_on_sigterm() -> None:
    """SIGTERM (a timeout, a kill) ends the tool like SIGINT: through its finally blocks and stop_all. Both are held
    inside stop_signals_held (SIGINT where it raises KeyboardInterrupt, Python's default, or was ignored)."""
    signal.signal(signal.SIGTERM, _exit_on_sigterm)
    if signal.getsignal(signal.SIGINT) in (signal.default_int_handler, signal.SIG_IGN):
        signal.signal(signal.SIGINT, _on_sigint)


def sigterm_ends_with_its_code(main: Callable[..., int]) -> Callable[..., int]:
    """A tool's ``main`` that SIGTERM ends returns SIGTERM_EXIT, whatever the SystemExit became on its way out.

    Python runs the handler at its next bytecode, which can be in Python code that C++ called back: a campaign's
    SIGTERM landed in the message class rclpy's ``take_response`` constructs (a parameter service's reply), and
    pybind11 handed the SystemExit on as a SystemError, so the campaign ended with 1 instead of 143 (its summary
    and the graph's stop were fine: the finally blocks ran). An except clause in ``main`` could turn it into the
    code of a bad input as well. The flag the handler sets decides instead."""

    @functools.wraps(main)
    def wrapped(*args, **kwargs) -> int:
        exit_on_sigterm()
        try:
            code = main(*args, **kwargs)
        except BaseException:
            if _sigterm_received:
                return SIGTERM_EXIT
            raise
        return SIGTERM_EXIT if _sigterm_received else code

    return wrapped


atexit.register(stop_all)
