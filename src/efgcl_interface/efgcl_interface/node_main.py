"""The lifecycle every node of this workspace shares: --help, init, build, spin, clean exit.

A node that fails to build (bad policy file, bad recording, bad parameters)
exits with code 2 and one clear line; `on_exit` runs in all cases.

SIGINT and SIGTERM only take note: the spin ends between two callbacks. rclpy's own handlers raise
KeyboardInterrupt wherever the main thread is, and that once landed half way through the executor
building a Task: the half-built Task's destructor then printed a traceback at exit (the sim bridge, a
fresh-clone CI run); one in 19 policy-node stops ended inside take_message; a recorder stopped in a
half-written record corrupts its file.

rclpy is imported when a node runs, so the contract package stays importable without ROS.
"""

from __future__ import annotations

import signal
import sys
from typing import Callable, Iterator, Optional, Sequence, Tuple, Type

EXECUTORS = ("single", "events")


def checked_executor(kind: str) -> str:
    """An executor parameter's value, refused (ValueError, one line) unless it is one of EXECUTORS."""
    if kind not in EXECUTORS:
        raise ValueError(f"executor must be one of {list(EXECUTORS)}, not {kind!r}")
    return kind


def make_executor(kind: str):
    """'single': rclpy's SingleThreadedExecutor (rclpy 7.1.6's multi-threaded one stalls under load);
    'events': rclpy.experimental.EventsExecutor, driven by spin_once (its spin() delivered no callbacks here)."""
    import rclpy.executors

    if kind == "events":
        from rclpy.experimental import EventsExecutor

        return EventsExecutor()
    if kind != "single":
        raise ValueError(f"executor must be one of {list(EXECUTORS)}, not {kind!r}")
    return rclpy.executors.SingleThreadedExecutor()


def ros_arguments_problem(rcl_message: str) -> str:
    """One line from rcl's refusal of the command line ("Couldn't parse parameter override rule: '-p x:=[1'.
    Error: ..., at .../parse.c:935, ..."): the argument it names and what is wrong, without rcl's file trail."""
    text = " ".join(rcl_message.split())
    text = text.removeprefix("failed to initialize rcl: ")
    head, _, detail = text.partition(". Error: ")
    detail = detail.split(", at ")[0]
    return (
        f"cannot read the ROS arguments: {head}"
        + (f" ({detail})" if detail else "")
        + (
            "; -p NAME:=VALUE takes a YAML value: a string YAML reads otherwise needs its quotes, -p include:=\"'[ji]mu'\""
            if "parameter override" in head
            else ""
        )
    )


def ros_argument_values(args: Sequence[str], flags: Sequence[str]) -> Iterator[Tuple[int, str]]:
    """(index, value) of each value that follows one of ``flags`` (``-p``, ``-r``, ``--params-file``) inside
    the command line's ``--ros-args ... [--]`` sections, in order."""
    inside, items = False, list(args)
    for i, arg in enumerate(items):
        if arg == "--ros-args":
            inside = True
        elif arg == "--":
            inside = False
        elif inside and arg in flags and i + 1 < len(items):
            yield i + 1, items[i + 1]


def parameter_override_problem(args: Sequence[str]) -> Optional[str]:
    """Why a ``-p NAME:=VALUE`` of the command line's ROS arguments is no parameter rcl can read (its VALUE
    must be YAML), or None."""
    import yaml

    for _, rule in ros_argument_values(args, ("-p", "--param")):
        _, sep, value = rule.partition(":=")
        if not sep:
            continue
        try:
            yaml.safe_load(value)
        except yaml.YAMLError as exc:
            return (
                f"cannot read the ROS arguments: Couldn't parse parameter override rule: '-p {rule}' "
                f"({type(exc).__name__}); -p NAME:=VALUE takes a YAML value: a string YAML reads otherwise "
                "needs its quotes, -p include:=\"'[ji]mu'\""
            )
    return None


def run_node(
    name: str,
    usage: str,
    factory: Callable,
    argv: Optional[Sequence[str]] = None,
    build_errors: Tuple[Type[BaseException], ...] = (ValueError,),
    until: Optional[Callable] = None,
    on_exit: Optional[Callable] = None,
    spin: Optional[Callable] = None,
    executor_factory: Optional[Callable] = None,
) -> int:
    """Build the node with ``factory()`` and spin it until a signal, a shutdown or ``until(node)``.

    ``spin(node, executor, running)``, where given, replaces the plain spin loop (the sim bridge's
    lockstep); it must return soon after ``running()`` turns false. ``executor_factory()``, where given,
    makes the executor (the simulated driver's takes its commands with their publisher's identity)."""
    import rclpy
    import rclpy.executors
    from rclpy._rclpy_pybind11 import RCLError
    from rclpy.signals import SignalHandlerOptions

    args = list(sys.argv if argv is None else argv)
    if "--help" in args or "-h" in args:
        print(usage)
        return 0
    # Python's default SIGINT handler (KeyboardInterrupt) stays until the node is built: a stop while
    # building is not a crash (exit 130)
    problem = parameter_override_problem(args)
    if problem:  # before rcl, which logs its own line about it first
        print(f"{name}: {problem}", file=sys.stderr)
        return 2
    try:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except RCLError as exc:  # a -p value that is not YAML, a malformed remap: rcl names the argument
        print(f"{name}: {ros_arguments_problem(str(exc))}", file=sys.stderr)
        return 2
    try:
        node = factory()
    except build_errors as exc:
        print(f"{name}: {exc}", file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    except KeyboardInterrupt:
        rclpy.try_shutdown()
        return 130
    code = 0
    stop = []
    # the handler only takes note; every loop checks running() between callbacks (each wait wakes at
    # least every 0.1 s). A flag, not a guard condition: the EventsExecutor supports none.
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.append(True))

    def running() -> bool:
        return rclpy.ok() and not stop

    executor = None
    try:
        executor = executor_factory() if executor_factory else make_executor(getattr(node, "executor_kind", "single"))
        executor.add_node(node)
        if spin is not None:
            spin(node, executor, running)
        else:
            while running() and not (until is not None and until(node)):
                executor.spin_once(timeout_sec=0.01 if until is not None else 0.1)
    except rclpy.executors.ExternalShutdownException:
        pass
    except SystemExit as exc:  # a node that ends itself (e.g. the recorder on a full disk) with its code
        code = exc.code if isinstance(exc.code, int) else 1
    except RCLError:
        if rclpy.ok():  # a real failure, not a callback racing an external shutdown
            raise
    finally:
        if on_exit is not None:
            on_exit(node)
        if executor is not None:
            executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return code or getattr(node, "exit_code", 0)
