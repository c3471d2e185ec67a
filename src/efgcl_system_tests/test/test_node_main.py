"""run_node, the lifecycle every node shares: a signal ends the spin between callbacks, never inside one.

rclpy's own SIGINT handler raises KeyboardInterrupt wherever the main thread is; once it landed inside
the executor building a Task, and the half-built Task printed a traceback at the bridge's exit (a
fresh-clone CI run). The node here is a plain rclpy node run by the real run_node in its own process."""

from __future__ import annotations

import os
import signal
import subprocess
import sys

import pytest
from efgcl_testing.ros_harness import next_domain

NODE = """
import os, sys, time
from rclpy.node import Node
from efgcl_interface.node_main import run_node

class Busy(Node):
    def __init__(self):
        super().__init__("busy_node")
        self.create_timer(0.01, self.work)
        self.calls = 0

    def work(self):
        self.calls += 1
        if self.calls == 3:
            print("callback started", flush=True)
            t0 = time.monotonic()
            # the signal arrives in here: the test sends it, then creates the file this callback waits for
            while not os.path.exists(os.environ["SIGNAL_SENT"]) and time.monotonic() - t0 < 60:
                time.sleep(0.001)
            print("callback finished", flush=True)

def bye(node):
    print(f"on_exit after {node.calls} calls", flush=True)

sys.exit(run_node("busy_node", "usage", Busy, sys.argv, on_exit=bye))
"""


@pytest.mark.ros
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_inside_a_callback_ends_the_spin_after_it(sig, tmp_path):
    sent = tmp_path / "signal_sent"
    env = dict(
        os.environ, ROS_DOMAIN_ID=str(next_domain()), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", SIGNAL_SENT=str(sent)
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", NODE], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env
    )
    try:
        assert proc.stdout.readline().strip() == "callback started"
        proc.send_signal(sig)  # while the callback runs: it waits for the file below
        sent.touch()
        out, _ = proc.communicate(timeout=90)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, out
    lines = out.splitlines()
    assert lines[0] == "callback finished", out  # the signal did not cut the callback short
    assert lines[1] == "on_exit after 3 calls", out  # and no callback ran after it
    assert "Traceback" not in out and "Exception ignored" not in out, out


TOOL = """
import os, signal, sys
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rcl_interfaces.srv import GetParameters
from efgcl_tools import processes

replies = []
build_reply = GetParameters.Response.__init__


def reply_with_a_signal(self, *args, **kwargs):
    # the server's reply is built in Python; the client's is built by C++ (take_response) calling this back:
    # the SIGTERM is sent there, and Python runs its handler inside the callback, as it did in the campaign
    replies.append(self)
    if len(replies) == 2:
        os.kill(os.getpid(), signal.SIGTERM)
    build_reply(self, *args, **kwargs)


@processes.sigterm_ends_with_its_code
def main():
    rclpy.init()
    try:
        server, client_node = rclpy.create_node("a_server"), rclpy.create_node("a_client")
        client = client_node.create_client(GetParameters, "/a_server/get_parameters")
        if not client.wait_for_service(timeout_sec=30):
            return 3
        GetParameters.Response.__init__ = reply_with_a_signal
        executor = SingleThreadedExecutor()
        executor.add_node(server)
        executor.add_node(client_node)
        future = client.call_async(GetParameters.Request(names=["use_sim_time"]))
        try:
            executor.spin_until_future_complete(future, timeout_sec=30)
        except BaseException as exc:
            print("raised", type(exc).__name__, "from", type(exc.__cause__).__name__, flush=True)
            raise
        return 4
    finally:
        print("finally ran", flush=True)
        rclpy.try_shutdown()


sys.exit(main())
"""


@pytest.mark.ros
def test_a_sigterm_inside_a_reply_rclpy_builds_ends_a_tool_with_143():
    """A campaign stopped with SIGTERM under load ended with 1: the signal landed in the message class rclpy's C++
    take_response constructs, and pybind11 passed the SystemExit on as a SystemError. The real rclpy path here."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(next_domain()), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    run = subprocess.run([sys.executable, "-c", TOOL], capture_output=True, text=True, env=env, timeout=120)
    assert "raised SystemError from SystemExit" in run.stdout, run.stdout + run.stderr  # how rclpy passes it on
    assert "finally ran" in run.stdout, run.stdout
    assert run.returncode == 143, run.stdout + run.stderr[-2000:]
