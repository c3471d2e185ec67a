"""One student through the policy node's own Controller on a simulated driver's engine, in one process and
in lockstep, without ROS: the quick sim-to-sim check (seconds) before the campaign (the gate, through the
real nodes and DDS). Judged like a campaign trial: the student's success test on the ground truth, sampled
at the campaign's 100 Hz.

    from efgcl_tools.engine_rollout import rollout
    rollout("policies/backflip_student.pt", "bullet", pd_rate=500.0)
"""

from __future__ import annotations

from typing import Dict, Optional

import numpy as np
from efgcl_driver_shell.engine import RealityGap

from efgcl_interface.artifact import load_artifact
from efgcl_interface.command import PHYSICS_RATE_HZ, SENSOR_RATE_HZ, MotorCommand
from efgcl_policy_node.controller import Controller, ControllerConfig, State
from kleiyn_description import robot

from .analysis import Run, motion_metrics

PHYSICS_DT = 1.0 / PHYSICS_RATE_HZ  # the simulated drivers' physics step (training's is efgcl_train.spec's)
# the sensor side of config/campaign/default.yaml at its edges: the IMU mounted 0.02 rad off, a gyro bias, noise
SENSOR_GAP = RealityGap(
    imu_tilt=(0.02, -0.015),
    gyro_bias=(0.02, -0.02, 0.01),
    gyro_noise=0.02,
    joint_pos_noise=0.005,
    joint_vel_noise=0.1,
    accel_noise=0.05,
)
TRUTH_DT = 0.01  # the campaign's ground-truth rate (lockstep bridge: ground_truth_rate 100 Hz)


def engine_class(driver: str):
    if driver == "bullet":
        from efgcl_bullet_driver.bullet_engine import BulletEngine

        return BulletEngine
    if driver == "mujoco":
        from efgcl_sim_bridge.simulator import Simulator

        return Simulator
    raise ValueError(f"driver {driver!r}: mujoco or bullet")


def rollout(
    policy: str,
    driver: str,
    pd_rate: float = PHYSICS_RATE_HZ,
    gap: RealityGap = RealityGap(),
    seed: int = 0,
    command: Optional[float] = None,
) -> Dict:
    """The motion metrics of one run (``success`` among them), with the states the controller went through."""
    artifact = load_artifact(str(policy))
    iface = artifact.interface
    command = sum(iface.command_range) / 2 if command is None else command
    ctl = Controller(artifact, ControllerConfig(command=command, auto_start=True))
    ctl.gains_verified = True  # the engine is built with the artifact's own gains below
    sim = engine_class(driver)(PHYSICS_DT, gap, iface.kp, iface.kd, 1.0, seed, pd_rate)
    steps = round(iface.control_dt / PHYSICS_DT)
    truth_every = round(TRUTH_DT / PHYSICS_DT)
    t, quat, ang_vel, com, rotation = [], [], [], [], []
    run_start, states = None, []
    zero = np.zeros(robot.NUM_JOINTS)
    limit = 10.0 + iface.episode_length_s  # stand-up, READY, the motion and its aftermath
    while sim.time < limit:
        now = sim.time
        q, dq, _ = sim.joint_state()
        ctl.on_joint_state(list(robot.JOINT_NAMES), q, dq, now)
        imu_quat, gyro, _ = sim.imu()
        ctl.on_imu(imu_quat, gyro, now)
        cmd = ctl.tick(now)
        if not states or states[-1] != cmd.state.value:
            states.append(cmd.state.value)
        if cmd.state == State.RUNNING and run_start is None:
            run_start = now
        if cmd.position is None:
            sim.set_damping()
        else:
            sim.command(MotorCommand(np.asarray(cmd.position, dtype=float), zero, zero))
        for _ in range(steps):
            sim.step(1)
            if sim.step_count % truth_every == 0:
                _, q_base, _, w_base, c = sim.ground_truth()
                t.append(sim.time)
                quat.append(q_base)
                ang_vel.append(w_base)
                com.append(c)
                rotation.append(sim.base_rotation.copy())  # as the driver publishes it (sim/rotation)
        if cmd.state == State.FAULT or (run_start is not None and now > run_start + iface.episode_length_s + 0.6):
            break
    if run_start is None:
        return {"success": False, "error": f"the motion never started: {states}, {ctl.reason}", "states": states}
    run = Run(path=f"{driver} engine rollout")
    run.t_com = run.t_gt = run.t_rot = np.array(t)
    run.com, run.gt_quat, run.gt_ang_vel = np.array(com), np.array(quat), np.array(ang_vel)
    run.rotation = np.array(rotation)
    run.run_start = run_start
    metrics = motion_metrics(run, iface.success_test(), command, iface.episode_length_s)
    metrics["states"] = states
    return metrics


def sensor_rollout(policy: str, driver: str, gap: RealityGap = RealityGap(), seed: int = 0, after: float = 1.0):
    """A student's motion on an engine with its sensors sampled at 500 Hz, as a driver sends them: (samples,
    truth, policy start), samples (stamp ns, q, dq, IMU quaternion, gyro, accelerometer) and truth (t, base
    position, base orientation, base angular velocity, CoM) at each; ``after`` s past the episode."""
    artifact = load_artifact(str(policy))
    iface = artifact.interface
    ctl = Controller(artifact, ControllerConfig(command=sum(iface.command_range) / 2, auto_start=True))
    ctl.gains_verified = True
    sim = engine_class(driver)(PHYSICS_DT, gap, iface.kp, iface.kd, 1.0, seed, PHYSICS_RATE_HZ)
    steps, every = round(iface.control_dt / PHYSICS_DT), round(1.0 / SENSOR_RATE_HZ / PHYSICS_DT)
    samples, truth, start, zero = [], [], None, np.zeros(robot.NUM_JOINTS)
    while sim.time < 12.0:
        now = sim.time
        q, dq, _ = sim.joint_state()
        quat, gyro, _ = sim.imu()
        ctl.on_joint_state(list(robot.JOINT_NAMES), q, dq, now)
        ctl.on_imu(quat, gyro, now)
        cmd = ctl.tick(now)
        start = now if cmd.state == State.RUNNING and start is None else start
        sim.set_damping() if cmd.position is None else sim.command(MotorCommand(np.asarray(cmd.position), zero, zero))
        for _ in range(steps):
            sim.step(1)
            if sim.step_count % every == 0:
                q, dq, _ = sim.joint_state()
                samples.append((sim.time_ns, q, dq, *sim.imu()))
                pos, rot, _, ang, com = sim.ground_truth()
                truth.append((sim.time, pos.copy(), rot.copy(), ang.copy(), com.copy()))
        if start is not None and now > start + iface.episode_length_s + after:
            break
    return samples, truth, start
