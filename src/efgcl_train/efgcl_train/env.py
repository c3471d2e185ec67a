"""Batched MuJoCo environment of KLEIYN with rsl_rl's VecEnv contract.

All simulations step natively in ``mujoco.batch.Batch`` (one ``rollout`` call
per control step records every physics substep's sensors), so there is no
per-env Python loop in the hot path; rewards and observations are array
operations over the whole batch. ``EnvConfig.backend: warp`` steps them in
MuJoCo Warp instead (physics.py), with the same tasks, rewards, assist,
observations and exported student. The env's code is written once against
the array API: numpy arrays with the CPU backend, torch tensors on the warp
device (views of warp's own memory) with the warp backend, so on a GPU the
state, the rewards, the assist forces and the observations never leave it.

Timing: physics at the model's timestep (5 ms; ``physics_rate_hz`` sets another), the policy at 50 Hz
(4 substeps). The actuators (``actuator``): ``position``, MuJoCo's position servos (kp, kd, torque limit)
inside every physics step, with implicit damping; or ``driver``, the motor drivers' model
(efgcl_interface.actuator: the equations the simulated drivers run, with the torque-speed line) at
``pd_rate_hz``, its torques held between PD ticks into torque motors. Each env keeps its own clock
t since its reset; the assist window and tau(t) read it. Episodes are never
started at random clock values: to spread the episode ends over iterations,
each env's *first* episode is truncated at a random length and not counted.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field
from typing import Dict, List, Optional

import mujoco
import numpy as np
import torch
from tensordict import TensorDict

from efgcl_interface.actuator import ACTUATOR_MODELS, as_torque_motors, motor_torque, pd_decimation
from efgcl_interface.arrays import to_host
from efgcl_interface.bodies import payload_inertia
from efgcl_interface.policy import PolicyInterface, conventions, interface_for
from efgcl_interface.success import AXES, ROTATION_SIGN, airborne_apex, airborne_time, tilt
from kleiyn_description import robot

from . import rewards
from .physics import make_physics, settle
from .rng import make_random
from .tasks import make_task
from .tasks.base import TaskConfig


@dataclass
class Randomization:
    """Per-episode physics randomisation (also makes evaluation episodes differ)."""

    friction: tuple = (0.7, 1.3)  # scale of the floor/foot sliding friction
    mass: tuple = (0.95, 1.05)  # scale of every link mass
    kp: tuple = (1.0, 1.0)  # scale of the PD gains (driver mismatch)
    kd: tuple = (1.0, 1.0)
    motor_strength: tuple = (1.0, 1.0)  # scale of the torque limit
    latency_steps: tuple = (0, 0)  # command latency in control periods (inclusive range)
    # command latency in s (uniform), as the drivers have it: a target reaches the motors at the first physics
    # step that late (actuator driver only; instead of latency_steps)
    command_latency: tuple = (0.0, 0.0)
    motor_no_load_speed: tuple = (0.0, 0.0)  # rad/s of the torque-speed line (0: none; actuator driver only)
    rotor_inertia: tuple = (1.0, 1.0)  # scale of the motors' reflected rotor inertia (the MJCF's armature)
    joint_friction: tuple = (1.0, 1.0)  # scale of the joints' Coulomb friction (the MJCF's frictionloss)
    # kg of a point mass on the base at its frame's origin (the gap vocabulary's payload_mass; the drivers' default
    # payload_offset); what a total mass scale cannot say: where the added mass sits
    payload_mass: tuple = (0.0, 0.0)
    joint_pos_noise: float = 0.0  # rad, sensor noise std
    joint_vel_noise: float = 0.0  # rad/s
    gyro_noise: float = 0.0  # rad/s
    gyro_bias: float = 0.0  # rad/s, per-episode constant


@dataclass
class EnvConfig:
    task: str = "jump"
    num_envs: int = 512
    seed: int = 0
    nthread: int = 1
    action_scale: float = 0.5
    action_clip: float = 3.0
    assist_enabled: bool = True
    randomization: Randomization = field(default_factory=Randomization)
    reward: rewards.RewardWeights = field(default_factory=rewards.RewardWeights)
    truncate_first_episode: bool = True
    backend: str = "cpu"  # physics: cpu (mujoco.batch) or warp (MuJoCo Warp, GPU if warp finds one)
    backend_device: str = ""  # warp device ("cuda:0", "cpu"); empty: warp's default
    # the actuators (efgcl_interface.actuator): "position", MuJoCo's position servos inside every physics step;
    # "driver", the motor drivers' model at pd_rate_hz (what the simulated drivers run, at PHYSICS_RATE_HZ)
    actuator: str = "position"
    physics_rate_hz: float = 0.0  # 0: the model's timestep (200 Hz)
    pd_rate_hz: float = 0.0  # actuator driver: the PD loop's rate (0: every physics step)


def check_actuators(cfg: EnvConfig, physics_dt: float, substeps: int) -> int:
    """The PD decimation of ``cfg``'s actuators (physics steps per PD tick), or one line (ValueError)."""
    if cfg.actuator not in ACTUATOR_MODELS:
        raise ValueError(f"env.actuator must be one of {list(ACTUATOR_MODELS)}, not {cfg.actuator!r}")
    if abs(substeps * physics_dt - robot.CONTROL_DT) > 1e-9 or substeps < 1:
        raise ValueError(
            f"env.physics_rate_hz {1.0 / physics_dt:g}: the control period {robot.CONTROL_DT:g} s must be a whole "
            "number of physics steps"
        )
    if cfg.actuator == "position":
        if cfg.pd_rate_hz:
            raise ValueError("env.pd_rate_hz needs env.actuator: driver (MuJoCo's servos run every physics step)")
        if any(cfg.randomization.motor_no_load_speed):
            raise ValueError("randomization.motor_no_load_speed needs env.actuator: driver (a servo has no such line)")
        if any(cfg.randomization.command_latency):
            raise ValueError(
                "randomization.command_latency needs env.actuator: driver (the servos take a target per control "
                "period: latency_steps)"
            )
        return 1
    if any(cfg.randomization.command_latency) and any(cfg.randomization.latency_steps):
        raise ValueError("randomization: command_latency (s) or latency_steps (control periods), not both")
    decimation = pd_decimation(physics_dt, cfg.pd_rate_hz or None)
    if substeps % decimation:
        raise ValueError(f"env.pd_rate_hz {cfg.pd_rate_hz:g}: the control period must be a whole number of PD ticks")
    return decimation


class KleiynEnv:
    """rsl_rl VecEnv over a physics backend; observation groups:
    ``policy`` (34, proprioception), ``privileged`` (teacher only).

    ``device`` is where the backend keeps the state and where the returned tensors are (``cpu`` for the CPU
    backend; warp's device, e.g. ``cuda:0``, for the warp backend): the runner builds PPO there."""

    def __init__(self, cfg: EnvConfig, task: Optional[TaskConfig] = None):
        self.cfg = cfg
        self.task = task or make_task(cfg.task)
        self.num_envs = n = cfg.num_envs
        self.model = mujoco.MjModel.from_xml_path(str(robot.mjcf_path()))
        m = self.model
        if cfg.physics_rate_hz:
            m.opt.timestep = 1.0 / cfg.physics_rate_hz
        self.driver_actuators = cfg.actuator == "driver"
        if self.driver_actuators:
            as_torque_motors(m)
        self.physics_dt = m.opt.timestep
        self.control_dt = robot.CONTROL_DT
        self.substeps = int(round(self.control_dt / self.physics_dt))
        self.pd_decimation = check_actuators(cfg, self.physics_dt, self.substeps)
        self.max_episode_length = int(round(self.task.episode_length_s / self.control_dt))
        self.num_actions = robot.NUM_JOINTS
        self.interface: PolicyInterface = interface_for(
            robot.description(),
            task=self.task.name,
            command_name=self.task.command_name,
            command_range=self.task.command_range,
            command_scale=self.task.command_scale,
            action_scale=cfg.action_scale,
            action_clip=cfg.action_clip,
            control_dt=self.control_dt,
            tau_lambda=self.task.tau_lambda,
            episode_length_s=self.task.episode_length_s,
            privileged_names=self.task.privileged,
            success=self.task.success_test().to_dict(),
            conventions=conventions(
                self.task.command_meaning(),
                1.0 / (self.physics_dt * self.pd_decimation),
                asdict(cfg.randomization),
                actuator={"model": cfg.actuator, "physics_rate_hz": 1.0 / self.physics_dt},
            ),
        )
        self.success_test = self.task.success_test()
        self._settle()
        self.physics = make_physics(cfg.backend, m, n, self.settled_data, cfg.nthread, cfg.backend_device)
        self.batch = getattr(self.physics, "batch", None)  # the CPU backend's mujoco.batch.Batch (render, demo)
        p = self.physics
        self.xp, self.device = xp, dev = p.xp, p.device
        self.host_arrays = isinstance(p.qpos, np.ndarray)  # numpy state (cpu backend) or torch on `device`
        self.rng = make_random(self.host_arrays, cfg.seed, dev)
        self._index_model()
        self.qpos, self.qvel, self.ctrl, self.xfrc, self.xpos, self.xipos = (
            p.qpos,
            p.qvel,
            p.ctrl,
            p.xfrc_applied,
            p.xpos,
            p.xipos,
        )
        # per-env model fields for randomisation
        self._friction = p.fields["geom_friction"]
        self._mass = p.fields["body_mass"]
        self._inertia = p.fields["body_inertia"]
        self._gain = p.fields["actuator_gainprm"]
        self._bias = p.fields["actuator_biasprm"]
        self._forcerange = p.fields["actuator_forcerange"]
        self._armature = p.fields["dof_armature"]
        self._ipos = p.fields["body_ipos"]
        self._frictionloss = p.fields["dof_frictionloss"]
        self.alpha = 1.0 if cfg.assist_enabled else 0.0

        def zeros(*shape, dtype=xp.float64):
            return xp.zeros(shape, dtype=dtype, device=dev)

        # per-env multiplier of the assist (1 in training; calibration.py sweeps magnitudes with it)
        self.assist_gain = zeros(n) + 1.0
        # per-env episode state (updated in place only: with torch they may be views rsl_rl or a caller holds,
        # and a tensor made inside torch.inference_mode could not be written outside it)
        self.t = zeros(n)
        self.episode_length_buf = torch.zeros(n, dtype=torch.long, device=dev)
        self.command = zeros(n)
        self.h_max_air = zeros(n)
        self.flight_time = zeros(n)
        self.rot_pitch = zeros(n)
        self.rot_roll = zeros(n)
        self.dq_prev = zeros(n, self.num_actions)
        # the driver actuators' per-env parameters (drawn at each reset; the servos' are model fields)
        self._kp = zeros(n, self.num_actions)
        self._kd = zeros(n, self.num_actions)
        self._torque_limit = zeros(n, self.num_actions)
        self._no_load_speed = zeros(n, 1)
        self._sensordata = None  # a control period's substeps of sensordata, filled a PD tick at a time
        # command latency: the targets of the last max-latency + 2 control periods; an env applies the target of
        # `latency` periods ago from its physics step `latency_substep` of each period, the one before until then
        # (latency_steps: whole periods, substep 0; command_latency: the drivers' seconds)
        r = cfg.randomization
        periods = max(int(r.latency_steps[1]), int(math.floor(r.command_latency[1] / self.control_dt + 1e-9)) + 1)
        self.target_queue = zeros(periods + 2, n, self.num_actions)
        self.latency = zeros(n, dtype=xp.int64)
        self.latency_substep = zeros(n, dtype=xp.int64)
        self.sub_period_latency = any(r.command_latency)
        self.gyro_bias = zeros(n, 3)
        self.episode_limit = zeros(n, dtype=xp.int64) + self.max_episode_length
        self.counted = zeros(n, dtype=xp.bool) | True  # False for truncated first episodes
        self.episode_return = zeros(n)
        self.episode_alpha = zeros(n)
        self.completed: List[Dict] = []  # finished-episode stats since last pop (arrays on the env's device)
        self._com_z = zeros(n) + self.standing_com_height  # CoM height of the latest substep
        self._com_factor = zeros(n) + 1.0  # the com sensor's correction for each env's drawn masses (_reset_envs)
        self._env_ids = xp.arange(n, device=dev)
        self.physics_seconds = 0.0  # time spent inside the physics backend's rollout
        self._reset_envs(self._env_ids)
        if cfg.truncate_first_episode:
            self.episode_limit[:] = self.rng.integers(1, self.max_episode_length + 1, n)
            self.counted[:] = False
        self._obs = self._observations()

    # ------------------------------------------------------------------ setup
    def _index_model(self) -> None:
        m = self.model
        xp, dev = self.xp, self.device

        def index(values) -> np.ndarray:  # an index array where the state is (numpy indices would copy per use)
            return xp.asarray(np.asarray(values, dtype=np.int64), device=dev)

        jids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name) for name in robot.JOINT_NAMES]
        self.qpos_idx = index([m.jnt_qposadr[j] for j in jids])
        self.dof_idx = index([m.jnt_dofadr[j] for j in jids])
        act_names = [m.actuator(i).name + "_joint" for i in range(m.nu)]
        if act_names != list(robot.JOINT_NAMES):
            raise RuntimeError(f"actuator order {act_names} is not the policy joint order")

        def sens(name: str) -> np.ndarray:
            s = m.sensor(name)
            return np.arange(s.adr[0], s.adr[0] + s.dim[0])

        self.s_com_z = int(sens("com_pos")[2])  # the CoM height's column in sensordata
        self.s_gyro = index(sens("imu_gyro"))
        self.s_trunk = index(np.concatenate([sens(f"{link}_touch") for link in robot.TRUNK_LINKS]))
        self.s_links = index(np.concatenate([sens(f"{link}_touch") for link in robot.COLLISION_LINKS]))
        self.s_feet = index(np.concatenate([sens(f"{foot}_touch") for foot in robot.FOOT_NAMES]))
        self.assist_body_ids = [m.body(name).id for name in self.task.assist.links]  # ints: no device reads
        self.base_body = m.body(robot.BASE_LINK).id  # where a payload sits (the drivers': efgcl_driver_shell.engine)
        # MuJoCo's com sensor (subtree_com) divides by body_subtreemass, a constant of the compiled model that the
        # per-env masses drawn here do not update: it read the true CoM x the drawn mass scale (heavier envs
        # "jumped higher"). The physics does not use it; _com_factor rescales the reading (the MuJoCo driver does
        # the same: efgcl_sim_bridge.simulator)
        self.robot_bodies = index(np.flatnonzero(m.body_rootid == m.body_rootid[self.base_body]))
        self.compiled_robot_mass = float(m.body_subtreemass[self.base_body])
        if not np.allclose(m.body_iquat[self.base_body], [1, 0, 0, 0]):
            raise RuntimeError(
                f"payload on {robot.BASE_LINK}: its inertia frame is rotated, which the env does not expect"
            )
        self.assist_bodies = index(self.assist_body_ids)
        self.q_stand = xp.asarray(robot.DEFAULT_POSE, dtype=xp.float64, device=dev)
        self.non_target_axes = xp.asarray(self.task.non_target_axes, dtype=xp.float64, device=dev)
        self.nominal = {k: xp.asarray(v, dtype=xp.float64, device=dev) for k, v in self.nominal.items()}

    def _settle(self) -> None:
        """The initial state: the keyframe, settled under PD for 1.5 s (the driver model's, with its actuators)."""
        control = None
        if self.driver_actuators:
            m, k = self.model, self.pd_decimation
            qa = [m.jnt_qposadr[m.joint(j).id] for j in robot.JOINT_NAMES]
            va = [m.jnt_dofadr[m.joint(j).id] for j in robot.JOINT_NAMES]

            def control(data: mujoco.MjData, step: int) -> None:
                if step % k == 0:
                    data.ctrl[:] = motor_torque(
                        data.qpos[qa], data.qvel[va], robot.DEFAULT_POSE, 0.0, 0.0, robot.KP, robot.KD, 0.0,
                        robot.TORQUE_LIMITS, 0.0,
                    )  # fmt: skip

        self.settled_data = settle(self.model, 1.5, control)
        self.standing_com_height = float(self.settled_data.subtree_com[1, 2])
        self.nominal = {
            "friction": self.model.geom_friction.copy(),
            "mass": self.model.body_mass.copy(),
            "inertia": self.model.body_inertia.copy(),
            "gain": self.model.actuator_gainprm.copy(),
            "bias": self.model.actuator_biasprm.copy(),
            "forcerange": self.model.actuator_forcerange.copy(),
            "armature": self.model.dof_armature.copy(),
            "ipos": self.model.body_ipos.copy(),
            "frictionloss": self.model.dof_frictionloss.copy(),
            "kp": robot.KP.copy(),
            "kd": robot.KD.copy(),
            "torque_limit": robot.TORQUE_LIMITS.copy(),
        }

    # ----------------------------------------------------------------- resets
    def set_alpha(self, alpha: float) -> None:
        self.alpha = float(alpha) if self.cfg.assist_enabled else 0.0

    def _reset_envs(self, ids) -> None:
        """Reset the envs ``ids`` (an index array where the state is) with new randomisation and command."""
        k = ids.shape[0]
        if k == 0:
            return
        xp = self.xp
        r = self.cfg.randomization
        rng = self.rng
        self.physics.reset_to_settled(ids)
        q = self.qpos[ids]
        q[:, self.qpos_idx] += rng.uniform(
            -self.task.init_joint_noise, self.task.init_joint_noise, (k, self.num_actions)
        )
        self._put(self.qpos, ids, q)
        self._put(self.ctrl, ids, self.q_stand)
        lo, hi = self.task.command_range
        self.command[ids] = rng.uniform(lo, hi, k)
        # physics
        nom = self.nominal
        self._put(self._friction, ids, nom["friction"] * rng.uniform(*r.friction, (k, 1, 1)))
        mass_scale = rng.uniform(*r.mass, (k, 1))
        self._put(self._mass, ids, nom["mass"] * mass_scale)
        self._put(self._inertia, ids, nom["inertia"] * mass_scale[:, :, None])
        kp_scale = rng.uniform(*r.kp, (k, 1))
        kd_scale = rng.uniform(*r.kd, (k, 1))
        if not self.driver_actuators:  # the servos' gains are model fields
            kp = kp_scale * nom["gain"][:, 0]
            kd = kd_scale * -nom["bias"][:, 2]
            gain = xp.asarray(xp.broadcast_to(nom["gain"], (k,) + tuple(nom["gain"].shape)), copy=True)
            bias = xp.asarray(xp.broadcast_to(nom["bias"], (k,) + tuple(nom["bias"].shape)), copy=True)
            gain[:, :, 0] = kp
            bias[:, :, 1] = -kp
            bias[:, :, 2] = -kd
            self._put(self._gain, ids, gain)
            self._put(self._bias, ids, bias)
        strength = rng.uniform(*r.motor_strength, (k, 1, 1))
        self._put(self._forcerange, ids, nom["forcerange"] * strength)
        self._kp[ids] = kp_scale * self.nominal["kp"]
        self._kd[ids] = kd_scale * self.nominal["kd"]
        self._torque_limit[ids] = strength[:, :, 0] * self.nominal["torque_limit"]
        self.latency[ids] = rng.integers(r.latency_steps[0], r.latency_steps[1] + 1, k)
        if any(r.command_latency):  # (drawn only then: the random stream of the rest stays what it was)
            self._draw_command_latency(ids, rng.uniform(*r.command_latency, k))
        self.gyro_bias[ids] = rng.normal(1.0, (k, 3)) * r.gyro_bias
        if self.driver_actuators:  # (drawn only here: a servo env's random stream stays what it was)
            self._no_load_speed[ids] = rng.uniform(*r.motor_no_load_speed, (k, 1))
        if tuple(r.rotor_inertia) != (1.0, 1.0):  # (drawn only then, for the same reason)
            self._put(self._armature, ids, nom["armature"] * rng.uniform(*r.rotor_inertia, (k, 1)))
        if tuple(r.joint_friction) != (1.0, 1.0):  # (drawn only then, for the same reason)
            self._put(self._frictionloss, ids, nom["frictionloss"] * rng.uniform(*r.joint_friction, (k, 1)))
        if tuple(r.payload_mass) != (0.0, 0.0):  # (drawn only then, for the same reason)
            self._add_payload(ids, mass_scale, rng.uniform(*r.payload_mass, k))
        drawn_mass = xp.sum(xp.astype(xp.take(self._mass[ids], self.robot_bodies, axis=1), xp.float64), axis=1)
        self._com_factor[ids] = self.compiled_robot_mass / drawn_mass
        self.target_queue[:, ids] = self.q_stand
        # episode bookkeeping
        self.t[ids] = 0.0
        self.episode_length_buf[torch.as_tensor(ids)] = 0
        self.h_max_air[ids] = 0.0
        self.flight_time[ids] = 0.0
        self.rot_pitch[ids] = 0.0
        self.rot_roll[ids] = 0.0
        self.dq_prev[ids] = 0.0
        self.episode_return[ids] = 0.0
        self.episode_alpha[ids] = 0.0
        self.episode_limit[ids] = self.max_episode_length
        self.counted[ids] = True

    def _draw_command_latency(self, ids, seconds) -> None:
        """An env's latency in s as whole control periods and the physics step of the period from which the
        newest of them applies: a target sent at a tick reaches the motors at the first physics step at or after
        the tick plus the latency, as the drivers' queue in simulated time has it (efgcl_driver_shell.engine)."""
        xp = self.xp
        periods = xp.floor(seconds / self.control_dt + 1e-9)
        substep = xp.ceil((seconds - periods * self.control_dt) / self.physics_dt - 1e-9)
        whole = substep >= self.substeps  # (a remainder within rounding of a period)
        periods, substep = xp.where(whole, periods + 1, periods), xp.where(whole, 0, substep)
        self.latency[ids] = xp.astype(periods, xp.int64)
        self.latency_substep[ids] = xp.astype(substep, xp.int64)

    def _add_payload(self, ids, mass_scale, payload) -> None:
        """The payload on the base of the envs ``ids`` (links already scaled by ``mass_scale``, shape (k, 1)):
        the drivers' definition (efgcl_interface.bodies.payload_inertia), for every env at once."""
        b, nom = self.base_body, self.nominal
        mass, ipos, inertia = payload_inertia(
            nom["mass"][b] * mass_scale[:, 0], nom["ipos"][b] + 0.0 * mass_scale, nom["inertia"][b] * mass_scale,
            payload, 0.0 * nom["ipos"][b],
        )  # fmt: skip
        masses, positions, inertias = self._mass[ids], self._ipos[ids], self._inertia[ids]
        masses[:, b], positions[:, b], inertias[:, b] = mass, ipos, inertia
        self._put(self._mass, ids, masses)
        self._put(self._ipos, ids, positions)
        self._put(self._inertia, ids, inertias)

    # every env's state: physics, randomised model fields, episode bookkeeping (what snapshot/restore carry)
    STATE = (
        "qpos", "qvel", "ctrl", "_friction", "_mass", "_inertia", "_gain", "_bias", "_forcerange", "_armature",
        "_ipos", "_frictionloss",
        "t", "command", "h_max_air", "flight_time", "rot_pitch", "rot_roll", "dq_prev", "target_queue", "latency",
        "latency_substep",
        "gyro_bias", "episode_limit", "counted", "episode_return", "episode_alpha", "_com_z", "_com_factor", "assist_gain",
        "episode_length_buf", "_kp", "_kd", "_torque_limit", "_no_load_speed",
    )  # fmt: skip

    def snapshot(self) -> Dict[str, np.ndarray]:
        """Every env's state as numpy arrays, for ``restore`` in another env of the same size (on another
        backend: the backends are compared from the same states, as their random draws differ)."""
        return {name: to_host(getattr(self, name)).copy() for name in self.STATE}

    def restore(self, snapshot: Dict[str, np.ndarray]) -> None:
        for name in self.STATE:
            array = getattr(self, name)
            value = np.asarray(snapshot[name])
            if tuple(value.shape) != tuple(array.shape):
                raise ValueError(f"snapshot {name} has shape {value.shape}, this env {tuple(array.shape)}")
            array[...] = value if isinstance(array, np.ndarray) else torch.as_tensor(value, device=self.device)
        self._obs = self._observations()

    def set_commands(self, command) -> None:
        """Fix every env's command (demos, evaluation at chosen targets; a number or an array)."""
        self.command[:] = self.as_state(command)
        self._obs = self._observations()

    def reset(self):
        self._reset_envs(self._env_ids)
        self._obs = self._observations()
        return self._obs

    def reseed(self, seed: int) -> None:
        """A fresh random stream for the resets and noise from here on (evaluation seeds)."""
        self.rng = make_random(self.host_arrays, seed, self.device)

    def as_state(self, values):
        """``values`` (numbers, numpy arrays) as a float64 array where the env's state is."""
        return self.xp.asarray(np.asarray(values, dtype=np.float64), device=self.device)

    def _put(self, array, ids, value) -> None:
        """``array[ids] = value`` in a physics array (float32 in warp), cast to its dtype: torch's indexed writes
        do not cast."""
        array[ids] = value if self.host_arrays else self.xp.astype(value, array.dtype)

    def _tensor(self, value) -> torch.Tensor:
        """A torch tensor of a state array for rsl_rl (numpy: sharing its memory; torch: itself)."""
        return torch.from_numpy(value) if self.host_arrays else value

    # ------------------------------------------------------------ observation
    def joint_state(self):
        return self.qpos[:, self.qpos_idx], self.qvel[:, self.dof_idx]

    def _observations(self) -> TensorDict:
        q, dq = self.joint_state()
        quat = self.qpos[:, 3:7]
        gyro = self.qvel[:, 3:6] + self.gyro_bias  # free-joint angular velocity is in the base frame
        r = self.cfg.randomization
        if r.joint_pos_noise or r.joint_vel_noise or r.gyro_noise:
            q = q + self.rng.normal(r.joint_pos_noise or 0.0, tuple(q.shape))
            dq = dq + self.rng.normal(r.joint_vel_noise or 0.0, tuple(dq.shape))
            gyro = gyro + self.rng.normal(r.gyro_noise or 0.0, tuple(gyro.shape))
        obs = self.interface.observation(q, dq, quat, gyro, self.command, self.t)
        priv = self.xp.astype(self._privileged(), self.xp.float32)
        return TensorDict({"policy": self._tensor(obs), "privileged": self._tensor(priv)}, batch_size=[self.num_envs])

    def height(self) -> np.ndarray:
        """h: CoM height minus the settled standing CoM height (current state)."""
        return self._com_z - self.standing_com_height

    def _privileged(self) -> np.ndarray:
        cols = {"height": self.height(), "max_height": self.h_max_air, "pitch": self.rot_pitch, "roll": self.rot_roll}
        return self.xp.stack([cols[name] for name in self.task.privileged], axis=1)

    def get_observations(self) -> TensorDict:
        return self._obs

    # ------------------------------------------------------------------ step
    def _apply_assist(self):
        """Write the assist force (scaled by alpha, inside its window) into xfrc_applied."""
        xp = self.xp
        pattern = self.task.assist
        self.xfrc[:, self.assist_bodies, :] = 0.0
        if self.alpha <= 0.0:
            return
        # every env inside the window (the others get zero force): no data-dependent shapes, so on a GPU
        # this needs no device -> host synchronisation
        active = xp.astype(pattern.active(self.t), xp.float64)
        force = (self.alpha * active * self.assist_gain)[:, None] * pattern.forces(self.command, robot.TOTAL_MASS)
        for body in self.assist_body_ids:
            # xfrc_applied acts at the body's com; the torque moves it to the frame origin
            arm = self.xpos[:, body] - self.xipos[:, body]
            self.xfrc[:, body, 0:3] = force
            self.xfrc[:, body, 3:6] = xp.linalg.cross(xp.astype(arm, xp.float64, copy=False), force)
        self.episode_alpha[...] = xp.where(active > 0.0, self.alpha, self.episode_alpha)

    def to_target(self, actions: torch.Tensor):
        """Joint targets from the policy's actions, where the state is (refuses non-finite actions)."""
        if self.host_arrays:
            a = actions.detach().cpu().numpy().astype(np.float64)
        else:
            a = actions.detach().to(device=self.device, dtype=torch.float64)
        if not bool(self.xp.all(self.xp.isfinite(a))):
            raise FloatingPointError("non-finite action")
        return self.interface.action_to_target(a)

    def motor_torques(self, target):
        """The driver actuators' torques now, every env, toward the joint targets ``target`` (n, 13): the
        contract's motor model with each env's drawn gains, limit and torque-speed line."""
        q, dq = self.joint_state()
        return motor_torque(
            q, dq, target, 0.0, 0.0, self._kp, self._kd, 0.0, self._torque_limit, self._no_load_speed
        )  # fmt: skip

    def _driver_rollout(self, target, previous):
        """A control period of physics under the driver actuators: at each PD tick the torques from the state
        then, held for the tick's physics steps (as the drivers' loop holds them), toward ``target``, or toward
        ``previous`` at the ticks before an env's latency_substep."""
        k, ticks = self.pd_decimation, self.substeps // self.pd_decimation
        for i in range(ticks):
            if self.sub_period_latency:
                arrived = (self.latency_substep <= i * k)[:, None]
                tau = self.motor_torques(self.xp.where(arrived, target, previous))
            else:
                tau = self.motor_torques(target)
            self.ctrl[...] = tau if self.host_arrays else self.xp.astype(tau, self.ctrl.dtype)
            part = self.physics.rollout(k)  # (the backend reuses its buffer: copied out below)
            if ticks == 1:
                return part
            if self._sensordata is None:
                shape = (self.num_envs, self.substeps, part.shape[2])
                self._sensordata = self.xp.empty(shape, dtype=part.dtype, device=self.device)
            self._sensordata[:, i * k : (i + 1) * k] = part
        return self._sensordata

    def step(self, actions: torch.Tensor):
        xp = self.xp
        target = self.to_target(actions)
        # command latency: the driver applies the target sent `latency` periods ago
        self.target_queue[...] = xp.roll(self.target_queue, 1, axis=0)
        self.target_queue[0] = target
        applied = self.target_queue[self.latency, self._env_ids]
        self._apply_assist()
        t_physics = time.perf_counter()
        if self.driver_actuators:
            # the target before, for the ticks ahead of an env's latency_substep (latency in s only)
            previous = self.target_queue[self.latency + 1, self._env_ids] if self.sub_period_latency else None
            sd = self._driver_rollout(applied, previous)
        else:
            self.ctrl[...] = applied
            sd = self.physics.rollout(self.substeps)
        self.physics_seconds += time.perf_counter() - t_physics  # for the benchmark's overhead ratio
        self.t += self.control_dt
        self.episode_length_buf += 1

        # --- per-substep quantities (contacts are checked at every substep)
        com_z = self.s_com_z
        trunk_contact = xp.any(sd[:, :, self.s_trunk] > 0.0, axis=(1, 2))
        link_force = xp.max(sd[:, :, self.s_links], axis=1)
        airborne = ~xp.any(sd[:, :, self.s_feet] > 0.0, axis=2)  # (n, substeps)
        com_sub = xp.astype(sd[:, :, com_z], xp.float64, copy=False) * self._com_factor[:, None]
        h_sub = com_sub - self.standing_com_height
        self.h_max_air[...] = xp.maximum(self.h_max_air, airborne_apex(h_sub, airborne, axis=1))
        self.flight_time += airborne_time(airborne, self.physics_dt, axis=1)
        gyro_sub = xp.astype(sd[:, :, self.s_gyro], xp.float64, copy=False)
        # flips: rotation accumulated from the base rate, with the success test's axis and sign
        self.rot_pitch += ROTATION_SIGN * xp.sum(gyro_sub[:, :, AXES["pitch"]], axis=1) * self.physics_dt
        self.rot_roll += ROTATION_SIGN * xp.sum(gyro_sub[:, :, AXES["roll"]], axis=1) * self.physics_dt
        self._com_z[...] = com_sub[:, -1]

        q, dq = self.joint_state()
        ddq = (dq - self.dq_prev) / self.control_dt
        self.dq_prev[...] = dq
        h = self.height()
        x = self.task_variable()
        terms = rewards.compute(
            self.cfg.reward,
            self.control_dt,
            x,
            self.task_target(),
            self.task.s_x,
            h,
            q,
            self.q_stand,
            self.qvel[:, 3:6],
            self.non_target_axes,
            link_force,
            trunk_contact,
            dq,
            ddq,
        )
        rew = terms["total"]
        self.episode_return += rew

        bad = ~xp.all(xp.isfinite(self.qpos), axis=1) | ~xp.all(xp.isfinite(self.qvel), axis=1)
        terminated = trunk_contact | bad
        length = self.episode_length_buf.numpy() if self.host_arrays else self.episode_length_buf
        time_out = (length >= self.episode_limit) & ~terminated
        done = terminated | time_out
        extras = {"time_outs": self._tensor(time_out), "log": {}}
        # an episode's stats are kept where the state is; pop_completed copies them to the host once per call
        done_ids = xp.nonzero(done)[0]  # the one device -> host synchronisation of a step (its length)
        if done_ids.shape[0]:
            success = self.success(done_ids) & ~terminated[done_ids]
            keep = self.counted[done_ids]
            ids = done_ids[keep]
            self.completed.append(
                {
                    "env_id": ids,
                    "success": success[keep],
                    "terminated": terminated[ids],
                    "command": self.command[ids],
                    "x": x[ids],
                    "h_final": h[ids],
                    "flight_time": self.flight_time[ids],
                    "alpha": self.episode_alpha[ids],
                    "return": self.episode_return[ids],
                }
            )
            self._reset_envs(done_ids)
            self._com_z[done_ids] = self.standing_com_height
        for key in ("task", "task_stand", "ang", "collision", "termination", "joint_vel", "joint_acc"):
            # a float for numpy; a 0-d tensor on the device for torch (rsl_rl and the runner read it later)
            mean = xp.mean(terms[key])
            extras["log"][f"/reward/{key}"] = float(mean) if self.host_arrays else mean
        self._obs = self._observations()
        return self._obs, self._tensor(xp.astype(rew, xp.float32)), self._tensor(done), extras

    # ------------------------------------------------------------- task logic
    def task_variable(self) -> np.ndarray:
        tv = self.task.target_variable
        if tv == "jump_height":
            return self.h_max_air
        if tv == "pitch":
            return self.rot_pitch
        if tv == "roll":
            return self.rot_roll
        raise ValueError(tv)

    def task_target(self) -> np.ndarray:
        return self.command

    def success(self, ids: np.ndarray) -> np.ndarray:
        """The paper's success test at episode end (plus the flight phase)."""
        ok = self.success_test.judge(
            self.task_target()[ids],
            self.task_variable()[ids],
            self.height()[ids],
            tilt(self.qpos[ids, 3:7]),
            self.flight_time[ids],
        )
        return self.xp.reshape(self.xp.asarray(ok, dtype=self.xp.bool), (-1,))

    def pop_completed(self) -> Dict[str, np.ndarray]:
        """Stats of the counted episodes finished since the last call, concatenated, as numpy arrays."""
        if not self.completed:
            return {}
        out = {k: to_host(self.xp.concat([c[k] for c in self.completed])) for k in self.completed[0]}
        self.completed = []
        return out if len(out["env_id"]) else {}
