"""The lockstep driver's hold between a campaign's trials, driven in-process (one node, no other process):
with wait_for_recorder and no recorder named, a reset's first tick waits until one is named; a named recorder
that never comes is waited for RECORDER_WAIT_S from its naming, then the tick goes on."""

import rclpy
from efgcl_driver_shell.driver_node import SimDriver
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter

from efgcl_driver_shell import driver_node
from efgcl_interface.command import DEFAULT_DRIVER_NODE, RECORDER_NODE_PARAMETER, WAIT_FOR_RECORDER_PARAMETER
from efgcl_sim_bridge.simulator import Simulator

SPINS = 60  # wake-ups of the held loop looked at (10 ms each at most)


def test_a_reset_first_tick_waits_while_no_recorder_is_named_and_goes_on_once_a_named_one_never_comes(monkeypatch):
    from efgcl_testing.ros_harness import next_domain

    monkeypatch.setattr(driver_node, "RECORDER_WAIT_S", 0.05)  # a named recorder's wait, short for the test
    rclpy.init(domain_id=next_domain(), args=["--ros-args", "-p", "lockstep:=true"])
    try:
        node = SimDriver(Simulator, DEFAULT_DRIVER_NODE)
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        node.set_parameters(
            [Parameter(WAIT_FOR_RECORDER_PARAMETER, value=True), Parameter(RECORDER_NODE_PARAMETER, value="")]
        )
        node.first_tick_pending = True  # a reset's first tick
        seen = []

        def running():  # each wake-up of the loop: is the first tick still held (not sent, not stepped)?
            seen.append((node.first_tick_pending, node.sim.time_ns))
            return len(seen) < SPINS

        node.lockstep_cycle(executor, running)
        # every wake-up until running() said stop found the tick held, far past a named recorder's 0.05 s
        assert all(held and t == 0 for held, t in seen[: SPINS - 1])

        node.set_parameters([Parameter(RECORDER_NODE_PARAMETER, value="no_such_recorder")])
        node.first_tick_pending = True
        seen.clear()
        node.lockstep_cycle(executor, running)
        # named but absent: after 0.05 s the first tick was sent (the loop went on to wait for its command)
        assert any(not held for held, _ in seen), seen[:5]
        node.destroy_node()
    finally:
        rclpy.shutdown()
