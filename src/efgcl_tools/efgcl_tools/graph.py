"""The simulated graph as the tools start it: where the installed parts are (efgcl_bringup's share, the
students), sim.launch.xml's arguments, starting its nodes the way `ros2 run` does, watching the policy's
state and the sim clock, and stopping them. The demo, the campaign, driver_conformance and the benchmarks
share it.
"""

from __future__ import annotations

import json
import os
import subprocess
import time
from pathlib import Path
from typing import Dict, List, Optional

from ament_index_python.packages import get_package_prefix

from efgcl_interface.command import DEFAULT_COMMANDER, DEFAULT_DRIVER_NODE, PHYSICS_RATE_HZ
from efgcl_interface.node_params import POLICY_NODE

from . import processes

TASKS = ("jump", "backflip", "lateral_flip")
EXCITATION = "excitation"  # identification's slow motion (efgcl_tools.excitation), played as a student is
MOTIONS = TASKS + (EXCITATION,)  # what a campaign runs
DRIVERS = ("mujoco", "bullet")  # sim.launch.xml's driver argument
ENGINES = {  # each driver's engine class (module, name): what it models, known before anything starts
    "mujoco": ("efgcl_sim_bridge.simulator", "Simulator"),
    "bullet": ("efgcl_bullet_driver.bullet_engine", "BulletEngine"),
}


def supported_gaps(driver: str) -> frozenset:
    """The gap terms a simulated driver's engine models (its SUPPORTED_GAPS, which the running driver also
    states in its read-only supported_gaps parameter)."""
    import importlib

    module, name = ENGINES[driver]
    return getattr(importlib.import_module(module), name).SUPPORTED_GAPS


def check_pd_rate(rate: float) -> None:
    """--pd-rate against the drivers' own rule (a whole fraction of the physics rate), before anything starts."""
    from efgcl_interface.actuator import pd_decimation

    try:
        pd_decimation(1.0 / PHYSICS_RATE_HZ, rate)
    except ValueError as exc:
        raise ValueError(f"--pd-rate {rate:g}: {exc}") from None


def student_path(share: Path, task: str) -> Path:
    """Where a task's student is installed (efgcl_bringup's share/policies, a copy of policies/); the excitation's
    artifact is policies/excitation.pt."""
    return share / "policies" / (f"{task}.pt" if task == EXCITATION else f"{task}_student.pt")


def ros2_run(package: str, executable: str, args, env, log, prefix=()):
    """Start <prefix>/lib/<package>/<executable>, as `ros2 run` resolves it (after a launch-prefix, if any)."""
    path = Path(get_package_prefix(package)) / "lib" / package / executable
    return processes.start(list(prefix) + [str(path)] + list(args), env=env, stdout=log, stderr=subprocess.STDOUT)


def ros_env(domain: int) -> Dict[str, str]:
    return dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1")


def share_dir() -> Path:
    """efgcl_bringup's installed share folder: launch files, node parameter files, gap files, students."""
    from ament_index_python.packages import get_package_share_directory

    return Path(get_package_share_directory("efgcl_bringup"))


REALTIME_PRIORITY = 50  # the policy node's SCHED_FIFO priority in a real-time run
BRIDGE_REALTIME_PREFIX = ("chrt", "-f", "45")  # the driver stand-in, below the policy node


def launch_arguments(
    task: str,
    policy: Path,
    command: float,
    lockstep: bool,
    gap_file: Optional[Path] = None,
    namespace: str = "",
    record: bool = True,
    bag: Optional[Path] = None,
    sensor_timeout_periods: float = POLICY_NODE.default("sensor_timeout_periods"),
    overwrite: bool = False,
    realtime: bool = False,
    driver: str = "mujoco",
    pd_rate: float = PHYSICS_RATE_HZ,
    estimator: bool = False,
    sensors_between_ticks: Optional[bool] = None,
    allow_slower_pd_loop: bool = False,
) -> Dict[str, str]:
    """sim.launch.xml's arguments for a run (what `ros2 launch efgcl_bringup sim.launch.xml ...` would get).
    ``realtime``: the policy node at SCHED_FIFO 50 and the bridge under ``chrt -f 45``, as on a robot (paced
    runs: on a busy machine a loop at normal priority misses its deadlines, which no lockstep run can)."""
    out = {
        "task": task,
        "policy": str(policy),
        "command": repr(float(command)),
        "lockstep": str(lockstep).lower(),
        "namespace": namespace,
        "record": str(record).lower(),
        "sensor_timeout_periods": repr(float(sensor_timeout_periods)),
        "overwrite": str(overwrite).lower(),
        "driver": driver,
        "pd_rate": repr(float(pd_rate)),
        "allow_slower_pd_loop": str(allow_slower_pd_loop).lower(),
        "estimator": str(estimator).lower(),
        "sensors_between_ticks": str(estimator if sensors_between_ticks is None else sensors_between_ticks).lower(),
    }
    if realtime:
        out.update(thread_priority=str(REALTIME_PRIORITY), bridge_prefix=" ".join(BRIDGE_REALTIME_PREFIX))
    if gap_file is not None:
        out["gap_file"] = str(gap_file)
    if bag is not None:
        out["bag"] = str(bag)
    return out


def start_graph(launch_file: Path, arguments: Dict[str, str], env, logs: Path) -> Dict[str, subprocess.Popen]:
    """Start every node the launch file describes, as `ros2 launch` would, one process each; the command
    lines go to logs/graph.json."""
    from .launch_xml import read_launch

    procs, graph = {}, []
    for spec in read_launch(str(launch_file), arguments):
        args = spec.ros_args()
        procs[spec.label] = ros2_run(
            spec.package, spec.executable, args, env, open(logs / f"{spec.label}.log", "w"), spec.prefix
        )
        graph.append(
            {
                "package": spec.package,
                "executable": spec.executable,
                "name": spec.name,
                "namespace": spec.namespace,
                "args": args,
                "prefix": spec.prefix,
            }
        )
    (logs / "graph.json").write_text(
        json.dumps({"launch_file": str(launch_file), "arguments": arguments, "nodes": graph}, indent=2)
    )
    return procs


class GraphWatcher:
    """A node of the launcher's own: follows /policy/state and /clock."""

    def __init__(self, domain: int, namespace: str = ""):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rosgraph_msgs.msg import Clock
        from std_msgs.msg import String

        from efgcl_interface import topics
        from efgcl_interface.timebase import stamp_ns

        self.context = rclpy.Context()
        self.context.init(domain_id=domain)
        ns = "/" + namespace.strip("/") if namespace else None
        self.node = rclpy.create_node("efgcl_demo", context=self.context, namespace=ns)
        self.states: List[str] = []
        self.clock_ns = None
        self.node.create_subscription(
            String,
            topics.POLICY_STATE,
            lambda m: self.states.append(m.data),
            topics.qos_profile(topics.STATE_QOS, depth=10),
        )

        self._clock_sub = None
        clock = "clock" if namespace else topics.CLOCK  # a namespaced robot's /clock is remapped under it
        self._clock_args = (Clock, clock, topics.qos_profile(topics.DEFAULT_QOS), stamp_ns)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def watch_clock(self, on: bool) -> None:
        """Follow /clock (500 Hz: only while needed, it costs this process a share of a core)."""
        if on and self._clock_sub is None:
            msg_type, topic, qos, to_ns = self._clock_args

            def on_clock(m):
                self.clock_ns = to_ns(m.clock)

            self._clock_sub = self.node.create_subscription(msg_type, topic, on_clock, qos)
        elif not on and self._clock_sub is not None:
            self.node.destroy_subscription(self._clock_sub)
            self._clock_sub, self.clock_ns = None, None

    def wait_sim_time(self, seconds: float, timeout: float, procs=()) -> bool:
        """Let `seconds` of simulated time pass (by /clock)."""
        self.watch_clock(True)
        self.spin_until(lambda: self.clock_ns is not None, timeout, procs)
        if self.clock_ns is None:
            return False
        end = self.clock_ns + int(seconds * 1e9)
        ok = self.spin_until(lambda: self.clock_ns >= end, timeout, procs)
        self.watch_clock(False)
        return ok

    def wait_clock_past(self, ns: int, timeout: float, procs=()) -> bool:
        """The driver's clock (by /clock) has reached ``ns``."""
        self.watch_clock(True)
        try:
            return self.spin_until(lambda: self.clock_ns is not None and self.clock_ns >= ns, timeout, procs)
        finally:
            self.watch_clock(False)

    def wait_for_estimate(self, timeout: float, procs=()) -> bool:
        """The state estimator has estimated up to the driver's time now: it is outside a lockstep graph's lock
        and falls behind it on a loaded machine, so a recorder stopped at once lost the estimate of a motion's
        end (seen: the recorded estimate ended 2.6 s of driver time early)."""
        from nav_msgs.msg import Odometry

        from efgcl_interface import topics
        from efgcl_interface.timebase import stamp_ns

        latest = [-1]
        sub = self.node.create_subscription(
            Odometry,
            topics.ODOM,
            lambda m: latest.__setitem__(0, stamp_ns(m.header.stamp)),
            topics.qos_profile(topics.DEFAULT_QOS, depth=100),
        )
        self.watch_clock(True)
        try:
            if not self.spin_until(lambda: self.clock_ns is not None, timeout, procs):
                return False
            target = self.clock_ns
            return self.spin_until(lambda: latest[0] >= target, timeout, procs)
        finally:
            self.watch_clock(False)
            self.node.destroy_subscription(sub)

    def spin_until(self, condition, timeout: float, procs=()) -> bool:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if condition():
                return True
            self.executor.spin_once(timeout_sec=0.02)
            if any(processes.poll(p) is not None for p in procs):
                return condition()
        return condition()

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()


def stop(
    procs: Dict[str, subprocess.Popen],
    order=(DEFAULT_COMMANDER, "state_estimator", DEFAULT_DRIVER_NODE, "mcap_recorder"),
) -> None:
    """The graph's processes, the policy first (it stops commanding), the recorder last (it finishes the file)."""
    processes.stop([procs[name] for name in order if name in procs] + [p for n, p in procs.items() if n not in order])
