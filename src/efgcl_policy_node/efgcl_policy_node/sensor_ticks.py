"""Sensor-synchronous control ticks without ROS: which sensor pair makes a tick, on the driver's clock.

In lockstep (``tick_on_sensors``) the policy node ticks on the driver's sensors rather than a timer. Joint
states and IMU messages are paired by stamp (the two topics may arrive in either order); the first complete
pair at or after each multiple of the control period (integer nanoseconds) is a tick. Around that, the
driver's clock may restart (a reset between campaign trials), stall or jump: ``SensorTicks.arrived`` says
for each message what the node must do, and keeps the bookkeeping; the node only carries it out.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, Callable, Optional

from efgcl_interface.pairing import StampPairs

CLOCK_OUTLIERS_ADOPTED = 50  # consecutive sensor pairs on a jumped driver clock before it is taken as the clock
PENDING_LIMIT = 2000  # half pairs kept per topic: a driver whose two topics never share a stamp keeps the newest

# what arrived() asks of the node
TICK = "tick"  # a control tick on this pair
RESTART = "restart"  # the driver's clock restarted after a reset: a fresh episode, ticking on this pair
DAMP = "damp"  # waiting for the driver's clock to restart after a reset: damping for this tick, no controller
OLD_CLOCK = "old_clock"  # the driver's clock did not advance: the pair is ignored (warn)
CLOCK_JUMP = "clock_jump"  # the driver's clock jumped forward: a driver fault (the outlier is not adopted)


@dataclass
class Decision:
    action: str
    js: Any = None
    imu: Any = None
    stamp: int = 0  # ns, driver clock
    jump_ns: int = 0  # CLOCK_JUMP: how far
    last_stamp: int = 0  # OLD_CLOCK: the newest tick's stamp
    announced: bool = True  # RESTART: after the node's own reset (False: the driver's clock restarted at 0 alone)


class SensorTicks:
    def __init__(
        self,
        period_ns: int,
        max_clock_step_ns: int,
        outliers_adopted: int = CLOCK_OUTLIERS_ADOPTED,
        wall: Callable[[], float] = time.monotonic,
    ):
        self.period_ns = int(period_ns)
        self.max_clock_step_ns = int(max_clock_step_ns)
        self.outliers_adopted = outliers_adopted
        self.wall = wall
        self.pairs = StampPairs(PENDING_LIMIT)  # messages by stamp awaiting their pair
        self.last_tick_stamp: Optional[int] = None
        self.next_tick_index: Optional[int] = None
        self.last_tick_wall: Optional[float] = None
        self.latest_pair = None  # the newest complete (joint state, IMU, stamp)
        self.expect_clock_restart = False
        self.clock_outliers = 0

    def drop_pending(self) -> None:
        """A fresh episode: half pairs of the old clock would pair up as a jump."""
        self.pairs.clear()

    def expect_restart(self) -> None:
        """After the node's reset: keep ticking on the old clock (damping) until the driver's clock restarts."""
        self.expect_clock_restart = self.last_tick_stamp is not None

    def ticked(self, stamp: int) -> None:
        """The node ticked (or commanded damping) on the pair stamped ``stamp``."""
        self.next_tick_index = stamp // self.period_ns + 1
        self.last_tick_stamp = stamp
        self.last_tick_wall = self.wall()

    def tick_overdue(self, limit_s: float) -> bool:
        """No tick for ``limit_s`` wall seconds since the first one (the watchdog: sensors that arrive but
        make no tick are as bad as silence)."""
        return self.last_tick_wall is not None and self.wall() - self.last_tick_wall > limit_s

    def arrived(self, kind: str, msg, stamp: int, running: bool) -> Optional[Decision]:
        """A sensor message (``kind`` 'js' or 'imu') stamped ``stamp`` ns; ``running``: the node has left
        PASSIVE (a jump of the driver's clock is a fault only then). None: nothing to do yet."""
        pair = self.pairs.add(kind, msg, stamp)
        if pair is None:
            return None
        js, imu = pair
        self.latest_pair = (js, imu, stamp)
        if self.last_tick_stamp is not None:
            # a simulated driver's reset restarts its clock at 0: announced by the node's own reset (a campaign
            # resets the policy first), or not (a /sim/reset alone, after which the lockstep driver waited for a
            # command no node sent: /clock froze for good)
            restarted = stamp == 0 < self.last_tick_stamp
            if stamp <= self.last_tick_stamp and (self.expect_clock_restart or restarted):
                # the driver's reset restarted its clock: a fresh episode from this pair
                announced = self.expect_clock_restart
                self.drop_pending()
                self.last_tick_stamp = self.next_tick_index = None
                self.expect_clock_restart = False
                return Decision(RESTART, js, imu, stamp, announced=announced)
            if self.expect_clock_restart and stamp // self.period_ns >= self.next_tick_index:
                # reset, waiting for the driver's clock to restart: no controller tick on the old clock (it
                # would stand up and judge a robot that is about to be reset), only damping for this tick
                self.ticked(stamp)
                return Decision(DAMP, js, imu, stamp)
            if stamp <= self.last_tick_stamp:
                return Decision(OLD_CLOCK, js, imu, stamp, last_stamp=self.last_tick_stamp)
            if stamp // self.period_ns < self.next_tick_index:
                return None  # a pair between two ticks
            jump = stamp - self.last_tick_stamp
            if jump > self.max_clock_step_ns and running and self.clock_outliers < self.outliers_adopted:
                # a driver fault; an outlier does not become the node's clock, so the ticks that follow on the
                # driver's normal clock keep commanding damping (a clock that stays there is adopted)
                self.clock_outliers += 1
                self.last_tick_wall = self.wall()
                return Decision(CLOCK_JUMP, js, imu, stamp, jump_ns=jump)
        self.clock_outliers = 0
        return Decision(TICK, js, imu, stamp)


STAMPS_ADOPTED = 25  # consecutive samples on a new clock (a driver restart) before a stamp check takes it


class StampCheck:
    """One sensor topic's stamps, judged as a driver's clock must behave: never before zero, and each sample
    after the one before by at most ``max_step_ns`` plus the wall time this node took since that one (a node that
    did not run for 1.2 s, a stalled process, legitimately reads samples 1.2 s on: refusing them faulted it as
    if the driver had gone silent). The stall counts from the last check before it, not from the last good
    sample: after a stall the node first reads the samples queued before it (stamped just after the last good
    one), and measured from those the driver's newest sample seemed to jump by the whole stall (a 2.0 s stall
    faulted the node in CI). That allowance explains one step (the first good sample that needs more than
    ``max_step_ns``) and lapses ``max_step_ns`` after the stall. A sample that breaks this is a bad sample
    (counted, named; the node does not use it, so a stream of them goes stale and faults). A clock that
    restarted (a driver reset: stamps back near zero) or resumed far ahead is taken once ``adopted`` samples in
    a row go on from there. ``wall``: this node's monotonic clock in ns."""

    def __init__(self, max_step_ns: int, adopted: int = STAMPS_ADOPTED, wall: Callable[[], int] = time.monotonic_ns):
        self.max_step_ns = int(max_step_ns)
        self.adopted = adopted
        self.wall = wall
        self.last: Optional[int] = None
        self.last_wall: Optional[int] = None  # when the last good sample was checked
        self.last_check_wall: Optional[int] = None  # when any sample was last checked
        self._stall_ns = 0  # the longest this node did not run lately: the step it explains (once)
        self._stall_until = 0  # wall ns after which that allowance lapses
        self._candidate: Optional[int] = None
        self._run = 0
        self.rejected = 0

    def _follows(self, prev: Optional[int], stamp: int, slack_ns: int = 0) -> bool:
        return prev is not None and prev < stamp <= prev + self.max_step_ns + slack_ns

    def check(self, stamp: int) -> Optional[str]:
        """None: a good sample; else why it is not."""
        if stamp < 0:
            self.rejected += 1
            return f"stamped {stamp * 1e-9:.3f} s, before the driver clock's zero"
        now = self.wall()
        if now > self._stall_until:
            self._stall_ns = 0
        if self.last_check_wall is not None and now - self.last_check_wall > self._stall_ns:
            self._stall_ns, self._stall_until = now - self.last_check_wall, now + self.max_step_ns
        self.last_check_wall = now
        slack = max(0, now - self.last_wall, self._stall_ns) if self.last_wall is not None else 0
        if self.last is None or self._follows(self.last, stamp, slack):
            if self.last is not None and stamp - self.last > self.max_step_ns:
                self._stall_ns = 0  # the stall explained this step; it explains no other
            self.last, self.last_wall, self._candidate, self._run = stamp, now, None, 0
            return None
        self._run = self._run + 1 if self._follows(self._candidate, stamp) else 1
        self._candidate = stamp
        if self._run >= self.adopted:  # a clock that goes on from there: the driver's new clock
            self.last, self.last_wall, self._candidate, self._run = stamp, now, None, 0
            return None
        self.rejected += 1
        step = (stamp - self.last) * 1e-9
        limit = (self.max_step_ns + slack) * 1e-9
        return f"stamped {stamp * 1e-9:.3f} s, {step:+.3f} s from the last good sample" + (
            " (the clock did not advance)" if step <= 0 else f" (more than {limit:g} s ahead)"
        )
