"""The lifecycle every node of this package shares: --help, init, build, spin, clean exit.

A node that fails to build (bad policy file, bad recording, bad parameters)
exits with code 2 and one clear line; SIGINT/SIGTERM end the spin quietly
(a callback racing rclpy's shutdown is not an error); `on_exit` runs in all cases.
"""

from __future__ import annotations

import signal
import sys
from typing import Callable, Optional, Sequence, Tuple, Type

import rclpy
from rclpy._rclpy_pybind11 import RCLError

EXECUTORS = ("single", "events")


def make_executor(kind: str):
    """'single': rclpy's SingleThreadedExecutor (rclpy 7.1.6's multi-threaded one stalls under load);
    'events': rclpy.experimental.EventsExecutor, driven by spin_once (its spin() delivered no callbacks here)."""
    if kind == "events":
        from rclpy.experimental import EventsExecutor

        return EventsExecutor()
    if kind != "single":
        raise ValueError(f"executor must be one of {list(EXECUTORS)}, not {kind!r}")
    return rclpy.executors.SingleThreadedExecutor()


def run_node(
    name: str,
    usage: str,
    factory: Callable,
    argv: Optional[Sequence[str]] = None,
    build_errors: Tuple[Type[BaseException], ...] = (ValueError,),
    until: Optional[Callable] = None,
    on_exit: Optional[Callable] = None,
    clean_signals: bool = False,
) -> int:
    """``clean_signals``: SIGINT/SIGTERM only set a flag that ends the spin between two callbacks, so a
    signal never interrupts a callback half way (the recorder: a record half written would corrupt the file)."""
    args = list(sys.argv if argv is None else argv)
    if "--help" in args or "-h" in args:
        print(usage)
        return 0
    if clean_signals:
        from rclpy.signals import SignalHandlerOptions

        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    else:
        rclpy.init(args=args)
    try:
        node = factory()
    except build_errors as exc:
        print(f"{name}: {exc}", file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    except KeyboardInterrupt:  # SIGINT while the node was still being built: a stop, not a crash
        rclpy.try_shutdown()
        return 130
    code = 0
    stop = []
    if clean_signals:
        # the handler only takes note; the spin loop ends between two callbacks (the wait wakes at least
        # every 0.1 s). A flag, not a guard condition: the EventsExecutor supports none.
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, lambda *_: stop.append(True))
    try:
        executor = make_executor(getattr(node, "executor_kind", "single"))
        executor.add_node(node)
        while rclpy.ok() and not stop and not (until is not None and until(node)):
            executor.spin_once(timeout_sec=0.01 if until is not None else 0.1)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    except SystemExit as exc:  # a node that ends itself (e.g. the recorder on a full disk) with its code
        code = exc.code if isinstance(exc.code, int) else 1
    except RCLError:
        if rclpy.ok():
            raise
    finally:
        if on_exit is not None:
            on_exit(node)
        node.destroy_node()
        rclpy.try_shutdown()
    return code or getattr(node, "exit_code", 0)
