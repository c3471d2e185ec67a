"""The policy node's sensor-synchronous tick scheduling without ROS (sensor_ticks.SensorTicks): pairing by
stamp, one tick per control period, the clock restart after a reset, a clock that stalls or jumps."""

from efgcl_policy_node.sensor_ticks import (
    CLOCK_JUMP,
    CLOCK_OUTLIERS_ADOPTED,
    DAMP,
    OLD_CLOCK,
    RESTART,
    TICK,
    SensorTicks,
)

MS = 1_000_000
PERIOD = 20 * MS


class Wall:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def both(ticks, stamp, running=True):
    """A joint state then an IMU message with one stamp: the decision on the completed pair."""
    assert ticks.arrived("js", f"js{stamp}", stamp, running) is None
    return ticks.arrived("imu", f"imu{stamp}", stamp, running)


def test_pairs_by_stamp_in_either_order_and_ticks_once_a_period():
    ticks = SensorTicks(PERIOD, 60 * MS)
    assert ticks.arrived("imu", "i0", 0, False) is None  # half a pair
    d = ticks.arrived("js", "j0", 0, False)
    assert (d.action, d.js, d.imu, d.stamp) == (TICK, "j0", "i0", 0)
    ticks.ticked(0)
    assert both(ticks, 2 * MS) is None  # within the same period: no tick (500 Hz sensors, 50 Hz control)
    assert both(ticks, 20 * MS).action == TICK
    ticks.ticked(20 * MS)
    # an IMU of a later stamp arrives first; the joint state of the earlier one cannot complete a tick any more
    assert ticks.arrived("imu", "i44", 44 * MS, True) is None
    assert ticks.arrived("js", "j40", 40 * MS, True) is None
    assert ticks.arrived("js", "j44", 44 * MS, True).action == TICK
    assert ticks.pairs.pending == {"js": {}, "imu": {}}


def test_a_driver_whose_topics_never_pair_keeps_a_bounded_number_of_halves():
    ticks = SensorTicks(PERIOD, 60 * MS)
    for k in range(5000):
        assert ticks.arrived("js", k, 2 * k + 1, True) is None
    assert len(ticks.pairs.pending["js"]) == 2000


def test_the_old_clock_and_a_restart_after_reset():
    wall = Wall()
    ticks = SensorTicks(PERIOD, 60 * MS, wall=wall)
    for k in range(3):
        assert both(ticks, k * PERIOD).action == TICK
        ticks.ticked(k * PERIOD)
    d = both(ticks, PERIOD)  # the clock went back, no reset asked
    assert d.action == OLD_CLOCK and d.last_stamp == 2 * PERIOD
    ticks.expect_restart()  # the node was reset: damp on the old clock until the driver's clock restarts
    assert both(ticks, 3 * PERIOD).action == DAMP and ticks.last_tick_stamp == 3 * PERIOD
    assert both(ticks, 3 * PERIOD + 2 * MS) is None
    d = both(ticks, 0)  # the driver's reset: its clock starts again at 0
    assert d.action == RESTART and ticks.last_tick_stamp is None and not ticks.expect_clock_restart


def test_a_clock_jump_is_a_fault_until_the_new_clock_is_adopted():
    wall = Wall()
    ticks = SensorTicks(PERIOD, 60 * MS, wall=wall)
    assert both(ticks, 0).action == TICK
    ticks.ticked(0)
    assert both(ticks, 10_000 * MS, running=False).action == TICK  # PASSIVE: a jump is only a new start
    ticks.ticked(10_000 * MS)
    decisions = [both(ticks, (20_000 + k * 20) * MS) for k in range(CLOCK_OUTLIERS_ADOPTED + 1)]
    assert [d.action for d in decisions[:-1]] == [CLOCK_JUMP] * CLOCK_OUTLIERS_ADOPTED
    assert decisions[0].jump_ns == 10_000 * MS
    assert decisions[-1].action == TICK  # a clock that stays there becomes the clock


def test_the_watchdog_counts_wall_time_since_the_last_tick():
    wall = Wall()
    ticks = SensorTicks(PERIOD, 60 * MS, wall=wall)
    assert not ticks.tick_overdue(0.5)  # no tick yet: nothing to watch
    ticks.ticked(0)
    wall.t = 0.4
    assert not ticks.tick_overdue(0.5)
    both(ticks, 0)  # sensors that arrive but make no tick do not feed the watchdog
    wall.t = 0.6
    assert ticks.tick_overdue(0.5)


def test_stamp_check_refuses_negative_backward_and_far_ahead_stamps_and_adopts_a_restarted_clock():
    from efgcl_policy_node.sensor_ticks import StampCheck

    c = StampCheck(max_step_ns=1_000_000_000, adopted=3)
    ms = 1_000_000
    assert c.check(10 * ms) is None and c.check(12 * ms) is None
    assert "before the driver clock's zero" in c.check(-5_000 * ms)
    assert "did not advance" in c.check(12 * ms)
    assert "ahead" in c.check(2**31 * 1_000 * ms)
    assert c.check(14 * ms) is None  # the clock went on: one outlier changed nothing
    # a driver reset: the clock restarts near zero; taken after 3 samples in a row on it
    assert c.check(2 * ms) is not None and c.check(4 * ms) is not None
    assert c.check(6 * ms) is None and c.check(8 * ms) is None
    assert c.rejected == 5


def test_stamp_check_allows_the_step_a_stall_of_the_node_itself_explains():
    """The node did not run for 1.5 s (SIGSTOP, a loaded machine): the samples it then reads are 1.5 s on, which
    is the driver going on, not its clock jumping; the same step without the node's stall is refused."""
    from efgcl_policy_node.sensor_ticks import StampCheck

    ms = 1_000_000
    wall = [0]
    c = StampCheck(max_step_ns=1_000 * ms, adopted=3, wall=lambda: wall[0])
    assert c.check(10 * ms) is None
    wall[0] += 1_500 * ms  # the node stalled
    assert c.check(1_512 * ms) is None
    wall[0] += 2 * ms
    assert "more than 1.002 s ahead" in c.check(3_100 * ms)  # no stall explains this one (2 ms of wall did)
    assert c.rejected == 1


def test_stamp_check_measures_the_stall_from_before_it_not_from_the_queued_samples_read_after_it():
    """CI (stop 41): the node stopped for 2.0 s; on resuming it first read a sample queued before the stall
    (stamped 20 ms after the last good one), and measured from that one the driver's newest sample, 2.0 s on,
    was refused as a jump: the node faulted on stale sensors. The stall explains that step, once; a jump after
    it, or after the allowance lapsed, is still refused."""
    from efgcl_policy_node.sensor_ticks import StampCheck

    ms = 1_000_000
    wall = [0]
    c = StampCheck(max_step_ns=1_000 * ms, adopted=3, wall=lambda: wall[0])
    assert c.check(10 * ms) is None
    wall[0] += 20 * ms
    assert c.check(30 * ms) is None
    wall[0] += 2_000 * ms  # the node stalled
    assert c.check(50 * ms) is None  # queued before the stall
    wall[0] += 12 * ms
    assert c.check(2_052 * ms) is None  # the driver's newest: 2.0 s on, as the stall explains
    wall[0] += 20 * ms
    assert "ahead" in c.check(4_052 * ms)  # the stall explained one step, not this one
    wall[0] += 20 * ms
    assert c.check(2_092 * ms) is None
    wall[0] += 1_500 * ms  # stalled again, and the driver paused with it
    assert c.check(2_112 * ms) is None
    wall[0] += 1_100 * ms  # the allowance lapsed 1 s after the stall: a 1.5 s jump 1.1 s later has 1.1 s of wall
    assert "more than 2.1 s ahead" in c.check(4_300 * ms)
    assert c.rejected == 2


def test_a_driver_clock_restarted_at_zero_without_the_nodes_reset_is_a_fresh_episode():
    """A /sim/reset alone: the lockstep driver's clock restarts at 0 and waits for a command; taking the pair as
    a stale one froze /clock for good. A step back elsewhere is still no restart (test above)."""
    ticks = SensorTicks(PERIOD, 60 * MS)
    for k in range(5):
        assert both(ticks, k * PERIOD).action == TICK
        ticks.ticked(k * PERIOD)
    d = both(ticks, 0)
    assert d.action == RESTART and d.announced is False
    ticks.ticked(0)
    assert both(ticks, 0).action == OLD_CLOCK  # the same first tick sent twice (a reset waiting for its recorder)
    ticks.expect_restart()
    assert both(ticks, 0).announced is True
