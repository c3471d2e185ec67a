"""Multi-process ROS 2 test helpers: real DDS on loopback, one domain per test.

Executables are resolved through the ament index exactly as `ros2 run` does
(<prefix>/lib/<pkg>/<exe>) and started as separate processes. The test side
is an rclpy node in its own Context on the same domain id. Every wait has a
timeout and polls a condition: never a fixed sleep for discovery.
"""

from __future__ import annotations

import atexit
import itertools
import os
import signal
import subprocess
import threading
import time
from pathlib import Path
from typing import Callable, Dict, List, Optional

import rclpy
from ament_index_python.packages import get_package_prefix
from rclpy.executors import SingleThreadedExecutor

_domains = itertools.count(int(os.environ.get("EFGCL_TEST_DOMAIN_BASE", "60")) + (os.getpid() % 40) * 3)


DOMAIN_LIMIT = 230  # ids drawn in [0, 230): the last three (230-232) stay free for a user's own runs


def stop_signal_for_children() -> None:
    """SIGINT handled here, so that it is SIG_DFL in the processes started from here: a test run as a background job
    (SIGINT ignored, inherited) started nodes and tools that ignored the SIGINT of ``stop`` (efgcl_tools.processes
    does the same for the tools)."""
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN and threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.default_int_handler)


def next_domain() -> int:
    return next(_domains) % DOMAIN_LIMIT


def next_domains(n: int) -> List[int]:
    """``n`` consecutive domain ids (a campaign's --jobs N graphs run on --domain, --domain + 1, ...): the draw
    wraps to 0 after the last id, so a run of ids that would wrap is skipped (a test whose PID put it at 229 once
    got [229, 0])."""
    while True:
        first = next_domain()
        if first + n <= DOMAIN_LIMIT:
            return [first] + [next_domain() for _ in range(n - 1)]


def executable(package: str, name: str) -> str:
    path = Path(get_package_prefix(package)) / "lib" / package / name
    if not (path.is_file() and os.access(path, os.X_OK)):
        raise FileNotFoundError(f"{path}: build the workspace (scripts/setup.sh)")
    return str(path)


_started: List["Proc"] = []


@atexit.register
def _stop_started() -> None:
    for proc in reversed(_started):
        proc.stop()


class Proc:
    def __init__(
        self,
        package: str,
        name: str,
        domain: int,
        params: Optional[Dict] = None,
        log_dir: Path = None,
        args: Optional[List[str]] = None,
        prefix: Optional[List[str]] = None,
    ):
        """`prefix`: a launch prefix, e.g. ["nice", "-n", "-10"] (it must exec the node, keeping the pid)."""
        cmd = list(prefix or []) + [executable(package, name)] + list(args or [])
        if params:
            cmd.append("--ros-args")
            for key, value in params.items():
                if isinstance(value, bool):
                    value = str(value).lower()
                elif isinstance(value, (list, tuple)):
                    value = "[" + ",".join(repr(float(v)) if not isinstance(v, str) else v for v in value) + "]"
                cmd += ["-p", f"{key}:={value}"]
        env = dict(
            os.environ,
            ROS_DOMAIN_ID=str(domain),
            ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
            PYTHONUNBUFFERED="1",
            RCUTILS_COLORIZED_OUTPUT="0",
        )
        self.log_path = (log_dir or Path("/tmp")) / f"{name}_{domain}.log"
        self.log = open(self.log_path, "w")
        # a session of its own (a terminal's Ctrl-C reaches the test, not the node); one a test or benchmark forgot
        # (or a timeout cut short) is stopped at exit
        stop_signal_for_children()
        self.popen = subprocess.Popen(cmd, stdout=self.log, stderr=subprocess.STDOUT, env=env, start_new_session=True)
        _started.append(self)

    def output(self) -> str:
        if not self.log.closed:
            self.log.flush()
        return self.log_path.read_text()

    def stop(self, sig=signal.SIGINT, timeout: float = 10.0) -> int:
        if self.popen.poll() is None:
            self.popen.send_signal(sig)
            try:
                self.popen.wait(timeout)
            except subprocess.TimeoutExpired:
                os.killpg(self.popen.pid, signal.SIGKILL)  # the node and anything it started in its session
                self.popen.wait()
        self.log.close()
        if self in _started:
            _started.remove(self)
        return self.popen.returncode


class RosTestNode:
    """An rclpy node for the test, in its own context on the given domain."""

    def __init__(self, domain: int, name: str = "efgcl_test"):
        self.context = rclpy.Context()
        self.context.init(domain_id=domain)
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def spin_until(self, condition: Callable[[], bool], timeout: float, what: str = "condition") -> None:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if condition():
                return
            self.executor.spin_once(timeout_sec=0.01)
        raise TimeoutError(f"timed out after {timeout} s waiting for {what}")

    def wait_for_readers(self, publishers, timeout: float, what: str = "the readers") -> None:
        """Until each of ``publishers`` has matched a reader: DDS's own match, which the graph runs ahead of. A
        reliable message published once ``count_subscribers`` sees the reader, but before the writer matched it,
        is never sent to that reader, and ``wait_for_all_acked`` does not wait for it (a recording lost its first
        /policy/state message of 300 this way, under CI's load)."""
        self.spin_until(lambda: all(p.get_subscription_count() > 0 for p in publishers), timeout, what)

    def call(self, client, request, timeout: float = 30.0, resend_after: Optional[float] = None):
        """The service's answer to ``request``. ``resend_after`` (for a request that may be repeated): send it
        again once if no answer came within that many seconds. ``service_is_ready`` sees only the request path
        matched; a server whose response writer has not matched the client's reader within rmw_fastrtps's
        100 ms drops the answer, which on a loaded machine, just after the server came up, happens."""
        self.spin_until(client.service_is_ready, timeout, client.srv_name)
        future = client.call_async(request)
        deadline = time.monotonic() + timeout
        if resend_after is not None:
            try:
                self.spin_until(future.done, resend_after, f"{client.srv_name} to answer")
            except TimeoutError:
                future = client.call_async(request)
        self.spin_until(future.done, max(0.0, deadline - time.monotonic()), f"{client.srv_name} to answer")
        return future.result()

    def spin_for(self, seconds: float) -> None:
        """Process callbacks for a span of time (a measurement window, not a discovery wait)."""
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.005)

    def policy_diagnostics(self, topic: str = "/diagnostics") -> Dict[str, str]:
        """A dict kept equal to the key/values of the policy node's latest /diagnostics status."""
        from diagnostic_msgs.msg import DiagnosticArray

        latest: Dict[str, str] = {}

        def on_diag(msg):
            for status in msg.status:
                if status.name == "efgcl_policy_node":
                    latest.clear()
                    latest.update({kv.key: kv.value for kv in status.values})

        self.node.create_subscription(DiagnosticArray, topic, on_diag, 10)
        return latest

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()


def run_demo(
    bag: Path, task: str = "jump", *extra: str, domain: Optional[int] = None, timeout: float = 300, **kwargs
) -> subprocess.CompletedProcess:
    """`demo --task TASK --bag BAG` on a fresh domain (lockstep unless extra says --paced), output captured."""
    return subprocess.run(
        [
            executable("efgcl_tools", "demo"),
            "--task",
            task,
            "--bag",
            str(bag),
            "--domain",
            str(next_domain() if domain is None else domain),
            *extra,
        ],
        capture_output=True,
        text=True,
        timeout=timeout,
        **kwargs,
    )
