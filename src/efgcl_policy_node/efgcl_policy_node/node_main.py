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
    """``clean_signals``: SIGINT/SIGTERM only set a flag that the spin loop checks between callbacks, so a
    signal never interrupts a callback half way (the recorder: a record half written would corrupt the file)."""
    args = list(sys.argv if argv is None else argv)
    if "--help" in args or "-h" in args:
        print(usage)
        return 0
    stop = []
    if clean_signals:
        from rclpy.signals import SignalHandlerOptions

        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, lambda *_: stop.append(True))
        until_signal = until

        def until(node):  # noqa: F811  (wraps the caller's condition)
            return bool(stop) or (until_signal is not None and until_signal(node))
    else:
        rclpy.init(args=args)
    try:
        node = factory()
    except build_errors as exc:
        print(f"{name}: {exc}", file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    code = 0
    try:
        # single-threaded executor: rclpy 7.1.6's multi-threaded one stalls under load
        if until is None:
            rclpy.spin(node)
        else:
            executor = rclpy.executors.SingleThreadedExecutor()
            executor.add_node(node)
            while rclpy.ok() and not until(node):
                executor.spin_once(timeout_sec=0.01)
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
