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
