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


class _Stop(Exception):
    """Raised by the guard condition a clean signal triggers: ends the spin."""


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
    """``clean_signals``: SIGINT/SIGTERM only trigger a guard condition whose callback ends the spin, so a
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
    code = 0
    if clean_signals:
        # the signal only triggers a guard condition; its callback ends the spin between two callbacks
        def _raise_stop():
            raise _Stop()

        guard = node.create_guard_condition(_raise_stop)
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, lambda *_: guard.trigger())
    try:
        # single-threaded executor: rclpy 7.1.6's multi-threaded one stalls under load
        if until is None:
            rclpy.spin(node)
        else:
            while rclpy.ok() and not until(node):
                rclpy.spin_once(node, timeout_sec=0.01)
    except _Stop:
        pass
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
