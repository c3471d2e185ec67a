"""The lifecycle every node of this package shares: --help, init, build, spin, clean exit.

A node that fails to build (bad policy file, bad recording, bad parameters)
exits with code 2 and one clear line; SIGINT/SIGTERM end the spin quietly
(a callback racing rclpy's shutdown is not an error); `on_exit` runs in all cases.
"""

from __future__ import annotations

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
) -> int:
    args = list(sys.argv if argv is None else argv)
    if "--help" in args or "-h" in args:
        print(usage)
        return 0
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
            while rclpy.ok() and not until(node):
                rclpy.spin_once(node, timeout_sec=0.01)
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
