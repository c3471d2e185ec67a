"""Real-time settings (issue 24): parameters like ros2_control's controller_manager's, applied at start with
one line each saying what was granted (or, where the OS refuses, a warning); bad values refused."""

import os
import signal

import pytest
from efgcl_testing.ros_harness import Proc, RosTestNode, next_domain

from efgcl_policy_node.realtime import GcPolicy, RealtimeSettings

STUDENT = os.path.join(os.path.dirname(__file__), "..", "..", "..", "policies", "jump_student.pt")


def test_settings_are_checked():
    for bad in ({"thread_priority": 100}, {"cpu_affinity": [os.cpu_count()]}, {"gc_policy": "never"}):
        with pytest.raises(ValueError):
            RealtimeSettings(**bad)
    RealtimeSettings(thread_priority=50, cpu_affinity=[0], lock_memory=True, gc_policy="outside_motions")


def test_gc_policy_outside_motions_pauses_collection_while_running():
    import gc

    policy = GcPolicy("outside_motions")
    try:
        policy.warmed_up()
        assert policy.frozen and gc.get_freeze_count() > 0
        policy.motion(True)
        assert not gc.isenabled()
        policy.motion(False)
        assert gc.isenabled()
    finally:
        gc.enable()
        gc.unfreeze()


@pytest.mark.ros
def test_policy_node_reports_the_granted_real_time_settings(tmp_path):
    domain = next_domain()
    node = Proc(
        "efgcl_policy_node",
        "policy_node",
        domain,
        {
            "policy": STUDENT,
            "thread_priority": 20,
            "cpu_affinity": "[0]",
            "lock_memory": True,
            "gc_policy": "outside_motions",
        },
        tmp_path,
    )
    tn = RosTestNode(domain)
    try:
        tn.spin_until(lambda: "state PASSIVE" in node.output(), 60, "the node, built")
        out = node.output()
        # this machine runs the tests as root, where all three are granted; elsewhere each is a warning
        for setting in ("SCHED_FIFO priority 20", "CPU affinity", "mlockall" if "refused" in out else "memory locked"):
            assert setting in out, out[-2000:]
        assert "Traceback" not in out
        with open(f"/proc/{node.popen.pid}/status") as f:
            status = f.read()
        if os.geteuid() == 0:
            assert "Cpus_allowed_list:\t0\n" in status
            # every thread: the middleware's receive threads deliver what the loop judges
            tids = [int(t) for t in os.listdir(f"/proc/{node.popen.pid}/task")]
            assert len(tids) > 3 and all(os.sched_getscheduler(t) == os.SCHED_FIFO for t in tids)
    finally:
        assert node.stop(signal.SIGINT) == 0, node.output()[-2000:]
        tn.close()
