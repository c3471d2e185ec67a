"""The estimator on synthetic motion (no simulator): a stance at a known height, a ballistic flight, a full turn,
and the samples it must refuse."""

import math

import numpy as np
import pytest
from efgcl_estimator.estimator import SensorPairs, StateEstimator

from kleiyn_description import kinematics, robot

DT_NS = 2_000_000  # 500 Hz
G = 9.81
LEGS = kinematics.BodyKinematics(robot.JOINT_NAMES, robot.FOOT_NAMES, robot.BASE_LINK)


def height(q):
    """The base height of a level robot standing on its lowest foot."""
    return float(-LEGS.foot_positions(q)[:, 2].min()) + robot.FOOT_RADIUS


def crouch(s):
    """The default pose bent by s (thighs forward, knees folded): lower as s grows, the feet under the hips."""
    q = robot.DEFAULT_POSE.copy()
    q[[1, 4, 7, 10]] += s
    q[[2, 5, 8, 11]] -= 2 * s
    return q


def stand(est, n, q=None, t0=0, quat=(1.0, 0, 0, 0), gyro=(0, 0, 0), accel=(0.0, 0.0, G)):
    q = robot.DEFAULT_POSE if q is None else q
    out = []
    for k in range(n):
        out.append(est.step(t0 + k * DT_NS, q, np.zeros(13), quat, gyro, accel))
    return out


def test_a_stance_at_a_known_height_holds_it_and_calibrates_the_gyro():
    est = StateEstimator()
    bias = np.array([0.02, -0.015, 0.01])
    out = stand(est, 1500, gyro=bias)
    e = out[-1]
    assert e.position[2] == pytest.approx(height(robot.DEFAULT_POSE), abs=1e-4)
    # until the bias is measured, it turns the legs' velocity a little; calibrated, the base stands still
    assert np.abs(e.velocity).max() < 1e-4 and np.abs(e.position - out[1000].position).max() < 1e-4
    assert all(e.contacts) and not e.flight
    assert e.calibrated and np.allclose(e.gyro_bias, bias, atol=1e-6) and e.mount_tilt < 1e-7
    assert np.abs(e.rotation).max() < 0.02  # the bias integrated only until it was measured


def test_a_body_at_rest_that_the_filter_puts_in_the_air_stands_on_its_feet_again():
    """A landing impact that the 500 Hz accelerometer samples in part can leave the filter a velocity error larger
    than a stance foot may move, so that no foot is found on the ground again (PyBullet Backflip: 0.8 m/s, the
    base 0.2 m high at the end). A body at rest whose legs reach below its trunk stands on its lowest feet; one
    whose feet do not (upside down) only gets its velocity zeroed."""
    from efgcl_estimator.estimator import EstimatorConfig

    finals = {}
    for name, cfg in (("rule", EstimatorConfig()), ("without the rule", EstimatorConfig(rest_margin=10.0))):
        est = StateEstimator(cfg=cfg)
        stand(est, 100)
        est.x[2] += 0.2  # what the impact left: too high, rising, and uncertain after a flight's prediction
        est.v[2] = 0.8
        est.P[2] = [0.05, 0.0, 0.25]
        finals[name] = stand(est, 100, t0=100 * DT_NS)[-1]
    e = finals["rule"]
    assert e.position[2] == pytest.approx(height(robot.DEFAULT_POSE), abs=0.005) and all(e.contacts)
    assert abs(e.velocity[2]) < 0.01
    assert finals["without the rule"].position[2] > height(robot.DEFAULT_POSE) + 0.1  # what the rule mends
    assert not any(finals["without the rule"].contacts)
    est = StateEstimator()
    flipped = (0.0, 1.0, 0.0, 0.0)  # pi about x: the feet above the base
    stand(est, 100)
    est.v[2] = 0.8
    e = stand(est, 100, t0=100 * DT_NS, quat=flipped, accel=(0.0, 0.0, -G))[-1]
    assert not any(e.contacts) and abs(e.velocity[2]) < 0.01


def test_a_ballistic_flight_is_followed_by_the_imu_and_landed_on_by_the_legs():
    """Legs extending from a crouch push the base up (the feet stay on the ground), it flies with the legs still
    (free fall), and lands on the extended legs: the estimate follows the flight to its apex."""
    est = StateEstimator()
    s0, push = 0.5, 0.15  # crouch, and the push's duration (s)
    stand(est, 500, q=crouch(s0))
    t = 500 * DT_NS
    n_push = round(push / 2e-3)
    ss = [s0 * (1 - (k / n_push) ** 2) for k in range(n_push + 1)]
    zs = [height(crouch(s)) for s in ss]
    dt = 2e-3
    v_lo = (zs[-1] - zs[-2]) / dt
    truth = []
    for k in range(1, n_push):
        acc = (zs[k + 1] - 2 * zs[k] + zs[k - 1]) / dt**2
        dq = (crouch(ss[k + 1]) - crouch(ss[k - 1])) / (2 * dt)
        est.step(t, crouch(ss[k]), dq, (1.0, 0, 0, 0), (0, 0, 0), (0.0, 0.0, acc + G))
        truth.append(zs[k])
        t += DT_NS
    z_lo, q_lo = zs[-1], crouch(0.0)
    flight, apex_est, k = [], -1.0, -1
    while True:  # ballistic from the lift-off (the sample after the push's last) until the feet are down again
        k += 1
        z = z_lo + v_lo * k * dt - 0.5 * G * (k * dt) ** 2
        if z < z_lo and k > 0:
            break
        e = est.step(t, q_lo, np.zeros(13), (1.0, 0, 0, 0), (0, 0, 0), (0.0, 0.0, 0.0))
        flight.append(e.flight)
        apex_est = max(apex_est, e.position[2])
        t += DT_NS
    apex = z_lo + v_lo**2 / (2 * G)
    assert apex_est == pytest.approx(apex, abs=0.005), (apex_est, apex)
    assert sum(flight) >= 0.8 * len(flight) and flight[len(flight) // 2]  # in the air all along, the ends aside
    # the landing: the body decelerates to rest over n_land samples, the legs folding under it (feet down)
    v_td, n_land = v_lo - G * k * dt, 60
    table_s = np.linspace(0.0, s0, 400)
    table_z = np.array([height(crouch(x)) for x in table_s])[::-1]
    fracs = np.arange(-1, n_land + 2) / n_land
    z_land = z_lo + v_td * n_land * dt * np.where(fracs < 1, fracs - 0.5 * fracs**2, 0.5)
    s_land = np.interp(z_land, table_z, table_s[::-1])
    for k in range(1, n_land + 1):
        acc = (z_land[k + 1] - 2 * z_land[k] + z_land[k - 1]) / dt**2
        dq = (crouch(s_land[k + 1]) - crouch(s_land[k - 1])) / (2 * dt)
        est.step(t, crouch(s_land[k]), dq, (1.0, 0, 0, 0), (0, 0, 0), (0.0, 0.0, acc + G))
        t += DT_NS
    z_now = z_land[n_land]
    after = stand(est, 100, q=crouch(s_land[n_land]), t0=t)
    assert not after[-1].flight and all(after[-1].contacts)
    assert after[-1].position[2] == pytest.approx(z_now, abs=3e-3)


def test_a_full_turn_is_unwrapped_with_no_jump_at_pi():
    est = StateEstimator()
    stand(est, 500)
    rate = -2 * math.pi  # a backflip's pitch rate (nose up), one turn a second
    t, rotation = 500 * DT_NS, []
    for k in range(1, 501):
        angle = rate * k * 2e-3
        quat = (math.cos(angle / 2), 0.0, math.sin(angle / 2), 0.0)
        e = est.step(t, robot.DEFAULT_POSE, np.zeros(13), quat, (0.0, rate, 0.0), (0.0, 0.0, 0.0))
        rotation.append(e.rotation[1])
        t += DT_NS
    assert rotation[-1] == pytest.approx(-2 * math.pi, abs=0.01)  # the trapezoid of the step from rest: 6 mrad
    assert np.max(np.abs(np.diff(rotation))) < 0.02  # smooth through +-pi


def test_a_restarted_clock_calibrates_again_from_its_own_stand_and_a_gap_keeps_the_calibration():
    """A campaign's trials: each driver reset restarts the clock with a new IMU bias. The calibration kept across
    the restart made a trial's estimate depend on the trial before and on how long its aftermath stood."""
    first, second = np.array([0.02, -0.015, 0.01]), np.array([-0.01, 0.005, -0.02])
    est = StateEstimator()
    stand(est, 1500, gyro=first)
    restarted = stand(est, 400, gyro=second)  # the clock from 0 again: 0.8 s of the new stand
    fresh = stand(StateEstimator(), 400, gyro=second)  # an estimator that saw only the new stand
    assert restarted[-1].calibrated and np.array_equal(restarted[-1].gyro_bias, fresh[-1].gyro_bias)
    assert np.allclose(restarted[-1].gyro_bias, second, atol=1e-9)
    assert all(np.array_equal(a.position, b.position) for a, b in zip(restarted, fresh))
    # a gap in the same clock (the same robot, standing): the calibration stays
    gap = stand(est, 10, gyro=second, t0=400 * DT_NS + 10**9)
    assert np.allclose(gap[0].gyro_bias, second, atol=1e-9)


def test_bad_samples_are_refused_with_their_reason_and_make_no_estimate():
    pairs = SensorPairs(StateEstimator())
    names = list(robot.JOINT_NAMES)
    q, dq = robot.DEFAULT_POSE, np.zeros(13)
    assert pairs.imu((1.0, 0.0, 0.0, 0.0), (0, 0, 0), (0, 0, G), 0)[1] is None
    assert pairs.joint_state(names, q, dq, 0)[0] is not None  # a pair: an estimate
    for sample, words in (
        (pairs.imu((math.nan, 0, 0, 0), (0, 0, 0), (0, 0, G), DT_NS), "not a unit quaternion"),
        (pairs.imu((2.0, 0, 0, 0), (0, 0, 0), (0, 0, G), DT_NS), "norm 2.000"),
        (pairs.imu((1.0, 0, 0, 0), (math.inf, 0, 0), (0, 0, G), DT_NS), "not finite"),
        (pairs.joint_state(names[:-1], q[:-1], dq[:-1], DT_NS), "12 joint names"),
        (pairs.joint_state(names[:-1] + ["bogus"], q, dq, DT_NS), "unknown ['bogus']"),
        (pairs.joint_state(names, np.full(13, math.nan), dq, DT_NS), "not finite"),
        (pairs.joint_state(names, q, dq, -DT_NS), "before zero"),
    ):
        estimate, why = sample
        assert estimate is None and words in why, why
    assert pairs.rejected == {"js": 4, "imu": 3}


def test_the_estimate_messages_carry_the_estimates_numbers_in_their_fields():
    """The node and the offline tool publish an estimate as bytes refilled in place (efgcl_interface.cdr):
    decoded, each topic holds the estimate's numbers where REP 105 / the contract put them."""
    from efgcl_estimator.estimator import Estimate
    from efgcl_estimator.messages import ORIENTATION_VARIANCE, RATE_VARIANCE, EstimateMessages
    from geometry_msgs.msg import PointStamped, Vector3Stamped
    from nav_msgs.msg import Odometry
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState
    from tf2_msgs.msg import TFMessage

    from efgcl_interface import topics
    from kleiyn_description.kinematics import quat_from_axis_angle, quat_to_rotation

    rng = np.random.default_rng(3)
    q = np.asarray(quat_from_axis_angle(np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8]), 0.7))
    e = Estimate(
        stamp_ns=12_345_678_901, position=rng.normal(size=3), velocity=rng.normal(size=3), orientation=q,
        angular_velocity=rng.normal(size=3), rotation=rng.normal(size=3), contacts=[True, False, True, False],
        flight=False, com=rng.normal(size=3), com_velocity=rng.normal(size=3),
        position_variance=rng.uniform(size=3), velocity_variance=rng.uniform(size=3), calibrated=True,
        orientation_matrix=quat_to_rotation(q), foot_heights=rng.normal(size=4), foot_speeds=rng.normal(size=4),
    )  # fmt: skip
    data = EstimateMessages().serialized(e)
    odom = deserialize_message(data[topics.ODOM], Odometry)
    assert (odom.header.stamp.sec, odom.header.stamp.nanosec) == (12, 345_678_901)
    assert (odom.header.frame_id, odom.child_frame_id) == ("odom", robot.BASE_LINK)
    p, o = odom.pose.pose.position, odom.pose.pose.orientation
    assert [p.x, p.y, p.z] == e.position.tolist() and [o.w, o.x, o.y, o.z] == q.tolist()
    v = odom.twist.twist.linear
    np.testing.assert_array_equal([v.x, v.y, v.z], e.orientation_matrix.T @ e.velocity)  # in the base frame
    pc, tc = np.asarray(odom.pose.covariance).reshape(6, 6), np.asarray(odom.twist.covariance).reshape(6, 6)
    np.testing.assert_array_equal(np.diag(pc), [*e.position_variance, *[ORIENTATION_VARIANCE] * 3])
    np.testing.assert_array_equal(np.diag(tc), [*e.velocity_variance, *[RATE_VARIANCE] * 3])
    assert not (pc - np.diag(np.diag(pc))).any()
    c = deserialize_message(data[topics.ESTIMATE_COM], PointStamped).point
    r = deserialize_message(data[topics.ESTIMATE_ROTATION], Vector3Stamped).vector
    assert [c.x, c.y, c.z] == e.com.tolist() and [r.x, r.y, r.z] == e.rotation.tolist()
    contacts = deserialize_message(data[topics.ESTIMATE_CONTACTS], JointState)
    assert list(contacts.name) == list(robot.FOOT_NAMES) and contacts.effort.tolist() == [1.0, 0.0, 1.0, 0.0]
    assert contacts.position.tolist() == e.foot_heights.tolist()
    tf = deserialize_message(data[topics.TF], TFMessage).transforms[0]
    assert (tf.header.frame_id, tf.child_frame_id, tf.header.stamp) == ("odom", robot.BASE_LINK, odom.header.stamp)
    assert [tf.transform.translation.x, tf.transform.rotation.w] == [p.x, o.w]
