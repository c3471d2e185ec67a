"""The training env's driver actuators are the simulated drivers' motor model: one definition
(efgcl_interface.actuator), the same parameters, the same torques on the same trajectory."""

import mujoco
import numpy as np
import pytest
import torch
from efgcl_driver_shell.engine import RealityGap

from efgcl_interface.actuator import motor_torque
from efgcl_interface.command import PHYSICS_RATE_HZ, MotorCommand
from efgcl_sim_bridge.simulator import Simulator
from efgcl_train.env import EnvConfig, KleiynEnv, Randomization
from kleiyn_description import robot

CASES = {
    "nominal": ({}, {}),
    # a weaker motor with a torque-speed line: the limits bind during the jumps below
    "line": ({"motor_strength": (0.8, 0.8), "motor_no_load_speed": (12.0, 12.0)}, {"motor_strength": 0.8, "motor_no_load_speed": 12.0}),
    "pd_200hz": ({}, {}),
    "rotor_inertia": ({"rotor_inertia": (1.6, 1.6)}, {"rotor_inertia_scale": 1.6}),
    # a heavier robot with a payload on its base and stiffer joints: the closed loop's robot's terms
    # (results/closed_loop.md) that the env's randomisation applies by the drivers' definitions
    "payload_joint_friction": (
        {"mass": (1.05, 1.05), "payload_mass": (1.2, 1.2), "joint_friction": (1.8, 1.8)},
        {"mass_scale": 1.05, "payload_mass": 1.2, "joint_friction_scale": 1.8},
    ),
}  # fmt: skip


def _pair(case: str):
    ranges, gap = CASES[case]
    pd_rate = 200.0 if case == "pd_200hz" else 0.0
    rand = Randomization(**{"friction": (1.0, 1.0), "mass": (1.0, 1.0), **ranges})
    cfg = EnvConfig(
        num_envs=1,
        actuator="driver",
        physics_rate_hz=PHYSICS_RATE_HZ,
        pd_rate_hz=pd_rate,
        randomization=rand,
        assist_enabled=False,
        truncate_first_episode=False,
    )
    env = KleiynEnv(cfg)
    sim = Simulator(physics_dt=1.0 / PHYSICS_RATE_HZ, gap=RealityGap(**gap), pd_rate=pd_rate or None)
    # the simulator starts from the env's state (its settled, noised initial pose)
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    mujoco.mj_setState(sim.model, sim.data, np.asarray(env.batch.state[0]), spec)
    mujoco.mj_forward(sim.model, sim.data)
    return env, sim


@pytest.mark.parametrize("case", list(CASES))
def test_the_env_and_the_driver_apply_the_same_torques_on_the_same_trajectory(case):
    env, sim = _pair(case)
    rng = np.random.default_rng(3)
    worst_torque, worst_state, limited = 0.0, 0.0, 0
    for step in range(40):  # 0.8 s: a crouch and a push-off, targets far from the standing pose at times
        action = rng.uniform(-2.5, 2.5, robot.NUM_JOINTS) if step % 10 < 5 else np.zeros(robot.NUM_JOINTS)
        target = env.to_target(torch.as_tensor(action[None], dtype=torch.float32))[0]
        sim.command(MotorCommand(target.copy(), np.zeros(robot.NUM_JOINTS), np.zeros(robot.NUM_JOINTS)))
        # the env's own torque now, before it steps, against the driver's at the same state
        q, dq = sim.true_joints()
        env_tau = env.motor_torques(target[None])[0]
        sim.step(1)
        worst_torque = max(worst_torque, float(np.max(np.abs(env_tau - sim.last_torque))))
        limited += int(np.any(np.abs(sim.last_torque) >= 0.8 * robot.TORQUE_LIMITS - 1e-9))
        # both through the rest of the control period
        sim.step(env.substeps - 1)
        env.step(torch.as_tensor(action[None], dtype=torch.float32))
        qe, dqe = env.joint_state()
        qs, dqs = sim.true_joints()
        worst_state = max(worst_state, float(np.max(np.abs(qe[0] - qs))), float(np.max(np.abs(dqe[0] - dqs))))
    # one equation and the same parameters: the same torques at the same state, and the same motion
    assert worst_torque == 0.0, worst_torque
    assert worst_state < 1e-9, worst_state
    assert limited > 0  # the torque limit bound (the line's case: under its speed-derated limit)


def test_the_torque_speed_line_derates_driving_torque_only():
    """The equation's pieces, per env: an env without a line (0) keeps its full limit."""
    dq = np.array([[10.0], [10.0], [-10.0], [10.0]]) * np.ones((4, 13))
    q = np.zeros((4, 13))
    target = np.full((4, 13), 5.0)  # far ahead: the PD saturates
    target[2] = -5.0  # driving backwards
    target[3] = -5.0  # braking against the motion
    speed = np.array([[40.0], [0.0], [40.0], [40.0]])
    tau = motor_torque(q, dq, target, 0.0, 0.0, robot.KP, robot.KD, 0.0, robot.TORQUE_LIMITS, speed)
    np.testing.assert_allclose(tau[0], robot.TORQUE_LIMITS * 0.75)  # driving at a quarter of its no-load speed
    np.testing.assert_allclose(tau[1], robot.TORQUE_LIMITS)  # no line
    np.testing.assert_allclose(tau[2], -robot.TORQUE_LIMITS * 0.75)
    np.testing.assert_allclose(tau[3], -robot.TORQUE_LIMITS)  # braking keeps the full limit
    # the torch path (the warp env's) gives the same numbers
    t = motor_torque(
        *(torch.as_tensor(x) for x in (q, dq, target)), 0.0, 0.0, torch.as_tensor(robot.KP), torch.as_tensor(robot.KD),
        0.0, torch.as_tensor(robot.TORQUE_LIMITS), torch.as_tensor(speed),
    )  # fmt: skip
    np.testing.assert_array_equal(t.numpy(), tau)


def test_a_servo_env_refuses_what_only_the_driver_model_has():
    with pytest.raises(ValueError, match="needs env.actuator: driver"):
        KleiynEnv(EnvConfig(num_envs=1, randomization=Randomization(motor_no_load_speed=(40.0, 40.0))))
    with pytest.raises(ValueError, match="needs env.actuator: driver"):
        KleiynEnv(EnvConfig(num_envs=1, pd_rate_hz=100.0))
    with pytest.raises(ValueError, match="command_latency needs env.actuator: driver"):
        KleiynEnv(EnvConfig(num_envs=1, randomization=Randomization(command_latency=(0.0, 0.012))))
    with pytest.raises(ValueError, match="not both"):
        rand = Randomization(command_latency=(0.0, 0.012), latency_steps=(0, 1))
        KleiynEnv(EnvConfig(num_envs=1, actuator="driver", physics_rate_hz=PHYSICS_RATE_HZ, randomization=rand))
    with pytest.raises(ValueError, match="whole number of physics steps"):
        KleiynEnv(EnvConfig(num_envs=1, actuator="driver", physics_rate_hz=1000.0, pd_rate_hz=300.0))
    with pytest.raises(ValueError, match="env.actuator must be one of"):
        KleiynEnv(EnvConfig(num_envs=1, actuator="dc_motor"))


def test_rotor_inertia_is_drawn_per_env_over_the_motor_joints_only():
    """randomization.rotor_inertia scales each env's armature (the motors' reflected inertia): the joints' own
    entries, not the free base's (0 in the model), on either actuator model."""
    for actuator in ("position", "driver"):
        env = KleiynEnv(EnvConfig(num_envs=8, actuator=actuator, randomization=Randomization(rotor_inertia=(0.5, 2.0))))
        nominal = env.model.dof_armature
        scale = np.asarray(env._armature)[:, env.dof_idx] / nominal[env.dof_idx]
        assert np.all((scale >= 0.5) & (scale <= 2.0)) and np.ptp(scale[:, 0]) > 0.3, scale[:, 0]
        assert np.allclose(scale, scale[:, :1])  # one draw an env, every motor
        assert np.all(np.asarray(env._armature)[:, :6] == 0.0)


@pytest.mark.parametrize("latency", [0.012, 0.033])
def test_the_env_delays_a_target_in_seconds_as_the_driver_does(latency):
    """randomization.command_latency: a target reaches the env's motors at the first physics step at or after
    its tick plus the latency (12 ms: within the period; 33 ms: a period and 13 ms), as the driver's queue in
    simulated time has it: the same motion, where whole periods (0 or 1) do not give it."""
    runs = {}
    for name, env_latency in (("seconds", (latency, latency)), ("periods", None)):
        ranges = {"friction": (1.0, 1.0), "mass": (1.0, 1.0)}
        if env_latency:
            ranges["command_latency"] = env_latency
        else:
            ranges["latency_steps"] = (int(latency / robot.CONTROL_DT),) * 2
        cfg = EnvConfig(
            num_envs=1, actuator="driver", physics_rate_hz=PHYSICS_RATE_HZ, randomization=Randomization(**ranges),
            assist_enabled=False, truncate_first_episode=False,
        )  # fmt: skip
        env = KleiynEnv(cfg)
        sim = Simulator(physics_dt=1.0 / PHYSICS_RATE_HZ, gap=RealityGap(command_latency=latency))
        mujoco.mj_setState(sim.model, sim.data, np.asarray(env.batch.state[0]), mujoco.mjtState.mjSTATE_INTEGRATION)
        mujoco.mj_forward(sim.model, sim.data)
        zeros = np.zeros(robot.NUM_JOINTS)
        sim.active = MotorCommand(robot.DEFAULT_POSE.copy(), zeros, zeros)  # what the env's queue starts with
        rng = np.random.default_rng(4)
        worst, steps = 0.0, 0
        for step in range(30):
            action = rng.uniform(-2.0, 2.0, robot.NUM_JOINTS) if step % 8 < 4 else np.zeros(robot.NUM_JOINTS)
            target = env.to_target(torch.as_tensor(action[None], dtype=torch.float32))[0]
            sim.command(MotorCommand(target.copy(), zeros, zeros))
            sim.step(env.substeps)
            _, _, done, _ = env.step(torch.as_tensor(action[None], dtype=torch.float32))
            if bool(done[0]):  # the episode ended (a fall): the env has reset, the simulator has not
                break
            (qe, dqe), (qs, dqs) = env.joint_state(), sim.true_joints()
            worst = max(worst, float(np.max(np.abs(qe[0] - qs))), float(np.max(np.abs(dqe[0] - dqs))))
            steps += 1
        assert steps >= 15, (name, steps)  # 0.3 s of motion compared at least
        runs[name] = worst
    assert runs["seconds"] < 1e-9, runs
    assert runs["periods"] > 1e-3, runs  # whole periods are another robot: the test can tell
