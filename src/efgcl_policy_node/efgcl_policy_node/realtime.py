"""Real-time settings of a control process, as ros2_control's controller_manager has them: scheduling
priority (SCHED_FIFO), CPU affinity, memory locking, and a garbage-collector policy. No ROS here.

Each setting is applied once at start and reported in one line: what was granted, or, where the OS says no
(no privilege, no such CPU), a warning and the process goes on without it. The defaults change nothing
(safe on a laptop); robot.launch.xml turns them on for the robot's computer.
"""

from __future__ import annotations

import ctypes
import gc
import os
from dataclasses import dataclass, field
from typing import List, Sequence, Tuple

MCL_CURRENT, MCL_FUTURE = 1, 2  # <sys/mman.h>
GC_POLICIES = ("default", "outside_motions")


@dataclass
class RealtimeSettings:
    thread_priority: int = 0  # SCHED_FIFO priority 1..99 of the control thread (0: the OS's default policy)
    cpu_affinity: Sequence[int] = field(default_factory=list)  # CPUs the process may run on ([]: all)
    lock_memory: bool = False  # mlockall(MCL_CURRENT | MCL_FUTURE): no page faults in the loop
    gc_policy: str = "default"  # outside_motions: objects frozen after warm-up, no collection while RUNNING

    def __post_init__(self):
        if isinstance(self.thread_priority, bool) or not 0 <= int(self.thread_priority) <= 99:
            raise ValueError(f"thread_priority {self.thread_priority}: 0 (off) or a SCHED_FIFO priority 1..99")
        cpus = os.cpu_count() or 1
        bad = [c for c in self.cpu_affinity if not 0 <= int(c) < cpus]
        if bad:
            raise ValueError(f"cpu_affinity {list(self.cpu_affinity)}: this machine has CPUs 0..{cpus - 1}")
        if self.gc_policy not in GC_POLICIES:
            raise ValueError(f"gc_policy {self.gc_policy!r}: one of {list(GC_POLICIES)}")


def apply(settings: RealtimeSettings) -> List[Tuple[str, str]]:
    """Apply the settings to this process; [(level, line)] with level 'info' (granted) or 'warn' (refused)."""
    out = []
    if settings.thread_priority:
        # every thread of the process: the middleware's receive threads, started before this, deliver the
        # sensors the loop judges (with the control thread alone at FIFO, a busy machine starved them into
        # stale-sensor faults); threads started later inherit the policy
        param = os.sched_param(int(settings.thread_priority))
        try:
            threads = [int(t) for t in os.listdir("/proc/self/task")]
            for tid in threads:
                os.sched_setscheduler(tid, os.SCHED_FIFO, param)
            out.append(
                ("info", f"real-time: SCHED_FIFO priority {settings.thread_priority} granted ({len(threads)} threads)")
            )
        except OSError as exc:
            out.append(("warn", f"real-time: SCHED_FIFO priority {settings.thread_priority} refused ({exc.strerror})"))
    if settings.cpu_affinity:
        try:
            for tid in [int(t) for t in os.listdir("/proc/self/task")]:  # every thread, as for the priority
                os.sched_setaffinity(tid, {int(c) for c in settings.cpu_affinity})
            out.append(("info", f"real-time: CPU affinity {sorted(os.sched_getaffinity(0))} granted"))
        except OSError as exc:
            out.append(("warn", f"real-time: CPU affinity {list(settings.cpu_affinity)} refused ({exc.strerror})"))
    if settings.lock_memory:
        libc = ctypes.CDLL(None, use_errno=True)
        if libc.mlockall(MCL_CURRENT | MCL_FUTURE) == 0:
            out.append(("info", "real-time: memory locked (mlockall current and future)"))
        else:
            out.append(("warn", f"real-time: mlockall refused ({os.strerror(ctypes.get_errno())})"))
    if settings.gc_policy == "outside_motions":
        out.append(("info", "real-time: garbage collection outside motions only (frozen after warm-up)"))
    return out


class GcPolicy:
    """``outside_motions``: after warm-up the objects alive are frozen (never scanned again), and the collector
    is off while a motion runs; it collects once when the motion ends."""

    def __init__(self, policy: str):
        self.policy = policy
        self.frozen = False

    def warmed_up(self) -> None:
        if self.policy == "outside_motions" and not self.frozen:
            gc.collect()
            gc.freeze()
            self.frozen = True

    def motion(self, running: bool) -> None:
        if self.policy != "outside_motions":
            return
        if running:
            gc.disable()
        elif not gc.isenabled():
            gc.enable()
            gc.collect()
