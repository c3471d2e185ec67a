"""Batched MuJoCo environment of KLEIYN with rsl_rl's VecEnv contract.

All simulations step natively in ``mujoco.batch.Batch`` (one ``rollout`` call
per control step records every physics substep's sensors), so there is no
per-env Python loop in the hot path; rewards and observations are numpy
operations over the whole batch. ``EnvConfig.backend: warp`` steps them in
MuJoCo Warp instead (physics.py), with the same tasks, rewards, assist,
observations and exported student.

Timing: physics at the model's timestep (5 ms), the policy at 50 Hz (4
substeps). The PD loop is MuJoCo's position actuators (kp, kd, torque limit),
evaluated every substep as a motor driver would. Each env keeps its own clock
t since its reset; the assist window and tau(t) read it. Episodes are never
started at random clock values: to spread the episode ends over iterations,
each env's *first* episode is truncated at a random length and not counted.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field
from typing import Dict, List, Optional

import mujoco
import numpy as np
import torch
from tensordict import TensorDict

from efgcl_interface.policy import PolicyInterface, conventions, interface_for
from efgcl_interface.success import AXES, ROTATION_SIGN, tilt
from kleiyn_description import robot

from . import rewards
from .physics import make_physics, settle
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


class KleiynEnv:
    """rsl_rl VecEnv over ``mujoco.batch.Batch``; observation groups:
    ``policy`` (34, proprioception), ``privileged`` (teacher only)."""

    def __init__(self, cfg: EnvConfig, task: Optional[TaskConfig] = None, device: str = "cpu"):
        self.cfg = cfg
        self.task = task or make_task(cfg.task)
        self.device = device
        self.num_envs = n = cfg.num_envs
        self.rng = np.random.default_rng(cfg.seed)
        self.model = mujoco.MjModel.from_xml_path(str(robot.mjcf_path()))
        m = self.model
        self.physics_dt = m.opt.timestep
        self.control_dt = robot.CONTROL_DT
        self.substeps = int(round(self.control_dt / self.physics_dt))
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
            conventions=conventions(self.task.command_meaning(), 1.0 / self.physics_dt, asdict(cfg.randomization)),
        )
        self.success_test = self.task.success_test()
        self._index_model()
        self._settle()
        self.physics = make_physics(cfg.backend, m, n, self.settled_data, cfg.nthread, cfg.backend_device)
        self.batch = getattr(self.physics, "batch", None)  # the CPU backend's mujoco.batch.Batch (render, demo)
        p = self.physics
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
        self.alpha = 1.0 if cfg.assist_enabled else 0.0
        # per-env multiplier of the assist (1 in training; calibration.py sweeps magnitudes with it)
        self.assist_gain = np.ones(n)
        # per-env episode state
        self.t = np.zeros(n)
        self.episode_length_buf = torch.zeros(n, dtype=torch.long)
        self.command = np.zeros(n)
        self.h_max_air = np.zeros(n)
        self.flight_time = np.zeros(n)
        self.rot_pitch = np.zeros(n)
        self.rot_roll = np.zeros(n)
        self.dq_prev = np.zeros((n, self.num_actions))
        # command latency: the targets of the last max-latency + 1 control periods
        self.target_queue = np.zeros((cfg.randomization.latency_steps[1] + 1, n, self.num_actions))
        self.latency = np.zeros(n, dtype=np.int64)
        self.gyro_bias = np.zeros((n, 3))
        self.episode_limit = np.full(n, self.max_episode_length)
        self.counted = np.ones(n, dtype=bool)  # False for truncated first episodes
        self.episode_return = np.zeros(n)
        self.episode_alpha = np.zeros(n)
        self.completed: List[Dict[str, np.ndarray]] = []  # finished-episode stats since last pop
        self._com_z = np.full(n, self.standing_com_height)  # CoM height of the latest substep
        self.physics_seconds = 0.0  # time spent inside the physics backend's rollout
        self._reset_envs(np.arange(n))
        if cfg.truncate_first_episode:
            self.episode_limit[:] = self.rng.integers(1, self.max_episode_length + 1, n)
            self.counted[:] = False
        self._obs = self._observations()

    # ------------------------------------------------------------------ setup
    def _index_model(self) -> None:
        m = self.model
        jids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name) for name in robot.JOINT_NAMES]
        self.qpos_idx = np.array([m.jnt_qposadr[j] for j in jids])
        self.dof_idx = np.array([m.jnt_dofadr[j] for j in jids])
        act_names = [m.actuator(i).name + "_joint" for i in range(m.nu)]
        if act_names != list(robot.JOINT_NAMES):
            raise RuntimeError(f"actuator order {act_names} is not the policy joint order")

        def sens(name: str) -> np.ndarray:
            s = m.sensor(name)
            return np.arange(s.adr[0], s.adr[0] + s.dim[0])

        self.s_com = sens("com_pos")
        self.s_gyro = sens("imu_gyro")
        self.s_trunk = np.concatenate([sens(f"{link}_touch") for link in robot.TRUNK_LINKS])
        self.s_links = np.concatenate([sens(f"{link}_touch") for link in robot.COLLISION_LINKS])
        self.s_feet = np.concatenate([sens(f"{foot}_touch") for foot in robot.FOOT_NAMES])
        self.assist_bodies = np.array([m.body(name).id for name in self.task.assist.links])
        self.q_stand = robot.DEFAULT_POSE.copy()
        self.non_target_axes = np.asarray(self.task.non_target_axes, dtype=np.float64)

    def _settle(self) -> None:
        """The initial state: the keyframe, settled under PD for 1.5 s."""
        self.settled_data = settle(self.model, 1.5)
        self.standing_com_height = float(self.settled_data.subtree_com[1, 2])
        self.nominal = {
            "friction": self.model.geom_friction.copy(),
            "mass": self.model.body_mass.copy(),
            "inertia": self.model.body_inertia.copy(),
            "gain": self.model.actuator_gainprm.copy(),
            "bias": self.model.actuator_biasprm.copy(),
            "forcerange": self.model.actuator_forcerange.copy(),
        }

    # ----------------------------------------------------------------- resets
    def set_alpha(self, alpha: float) -> None:
        self.alpha = float(alpha) if self.cfg.assist_enabled else 0.0

    def _reset_envs(self, ids: np.ndarray) -> None:
        if len(ids) == 0:
            return
        k = len(ids)
        r = self.cfg.randomization
        rng = self.rng
        self.physics.reset_to_settled(ids)
        q = self.qpos[ids]
        q[:, self.qpos_idx] += rng.uniform(
            -self.task.init_joint_noise, self.task.init_joint_noise, (k, self.num_actions)
        )
        self.qpos[ids] = q
        self.ctrl[ids] = robot.DEFAULT_POSE
        lo, hi = self.task.command_range
        self.command[ids] = rng.uniform(lo, hi, k)
        # physics
        nom = self.nominal
        self._friction[ids] = nom["friction"] * rng.uniform(*r.friction, (k, 1, 1))
        mass_scale = rng.uniform(*r.mass, (k, 1))
        self._mass[ids] = nom["mass"] * mass_scale
        self._inertia[ids] = nom["inertia"] * mass_scale[:, :, None]
        kp = rng.uniform(*r.kp, (k, 1)) * nom["gain"][:, 0]
        kd = rng.uniform(*r.kd, (k, 1)) * -nom["bias"][:, 2]
        gain = np.broadcast_to(nom["gain"], (k,) + nom["gain"].shape).copy()
        bias = np.broadcast_to(nom["bias"], (k,) + nom["bias"].shape).copy()
        gain[:, :, 0] = kp
        bias[:, :, 1] = -kp
        bias[:, :, 2] = -kd
        self._gain[ids] = gain
        self._bias[ids] = bias
        self._forcerange[ids] = nom["forcerange"] * rng.uniform(*r.motor_strength, (k, 1, 1))
        self.latency[ids] = rng.integers(r.latency_steps[0], r.latency_steps[1] + 1, k)
        self.gyro_bias[ids] = rng.normal(0.0, 1.0, (k, 3)) * r.gyro_bias
        self.target_queue[:, ids] = robot.DEFAULT_POSE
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

    def set_commands(self, command) -> None:
        """Fix every env's command (demos, evaluation at chosen targets)."""
        self.command[:] = command
        self._obs = self._observations()

    def reset(self):
        self._reset_envs(np.arange(self.num_envs))
        self._obs = self._observations()
        return self._obs

    # ------------------------------------------------------------ observation
    def joint_state(self):
        return self.qpos[:, self.qpos_idx], self.qvel[:, self.dof_idx]

    def _observations(self) -> TensorDict:
        q, dq = self.joint_state()
        quat = self.qpos[:, 3:7]
        gyro = self.qvel[:, 3:6] + self.gyro_bias  # free-joint angular velocity is in the base frame
        r = self.cfg.randomization
        if r.joint_pos_noise or r.joint_vel_noise or r.gyro_noise:
            q = q + self.rng.normal(0.0, r.joint_pos_noise or 0.0, q.shape)
            dq = dq + self.rng.normal(0.0, r.joint_vel_noise or 0.0, dq.shape)
            gyro = gyro + self.rng.normal(0.0, r.gyro_noise or 0.0, gyro.shape)
        obs = self.interface.observation(q, dq, quat, gyro, self.command, self.t)
        priv = self._privileged()
        return TensorDict(
            {"policy": torch.from_numpy(obs), "privileged": torch.from_numpy(priv.astype(np.float32))},
            batch_size=[self.num_envs],
        )

    def height(self) -> np.ndarray:
        """h: CoM height minus the settled standing CoM height (current state)."""
        return self._com_z - self.standing_com_height

    def _privileged(self) -> np.ndarray:
        cols = {"height": self.height(), "max_height": self.h_max_air, "pitch": self.rot_pitch, "roll": self.rot_roll}
        return np.stack([cols[name] for name in self.task.privileged], axis=1)

    def get_observations(self) -> TensorDict:
        return self._obs

    # ------------------------------------------------------------------ step
    def _apply_assist(self) -> np.ndarray:
        """Write the assist force (scaled by alpha, inside its window) into xfrc_applied."""
        pattern = self.task.assist
        self.xfrc[:, self.assist_bodies, :] = 0.0
        active = pattern.active(self.t) & (self.alpha > 0.0)
        if active.any():
            ids = np.nonzero(active)[0]
            force = self.alpha * self.assist_gain[ids, None] * pattern.forces(self.command[ids], robot.TOTAL_MASS)
            for j, body in enumerate(self.assist_bodies):
                # xfrc_applied acts at the body's com; the torque moves it to the frame origin
                arm = self.xpos[ids, body] - self.xipos[ids, body]
                self.xfrc[ids, body, 0:3] = force
                self.xfrc[ids, body, 3:6] = np.cross(arm, force)
            self.episode_alpha[ids] = self.alpha
        return active

    def step(self, actions: torch.Tensor):
        n = self.num_envs
        a = actions.detach().cpu().numpy().astype(np.float64)
        if not np.all(np.isfinite(a)):
            raise FloatingPointError("non-finite action")
        target = self.interface.action_to_target(a)
        # command latency: the driver applies the target sent `latency` periods ago
        self.target_queue = np.roll(self.target_queue, 1, axis=0)
        self.target_queue[0] = target
        self.ctrl[:] = self.target_queue[self.latency, np.arange(n)]
        self._apply_assist()
        t_physics = time.perf_counter()
        sd = self.physics.rollout(self.substeps)
        self.physics_seconds += time.perf_counter() - t_physics  # for the benchmark's overhead ratio
        self.t += self.control_dt
        self.episode_length_buf += 1

        # --- per-substep quantities (contacts are checked at every substep)
        trunk_contact = (sd[:, :, self.s_trunk] > 0.0).any(axis=(1, 2))
        link_force = sd[:, :, self.s_links].max(axis=1)
        airborne = ~(sd[:, :, self.s_feet] > 0.0).any(axis=2)  # (n, substeps)
        h_sub = sd[:, :, self.s_com[2]] - self.standing_com_height
        self.h_max_air = np.maximum(self.h_max_air, np.where(airborne, h_sub, -np.inf).max(axis=1))
        self.flight_time += airborne.sum(axis=1) * self.physics_dt
        gyro_sub = sd[:, :, self.s_gyro]
        # flips: rotation accumulated from the base rate, with the success test's axis and sign
        self.rot_pitch += ROTATION_SIGN * gyro_sub[:, :, AXES["pitch"]].sum(axis=1) * self.physics_dt
        self.rot_roll += ROTATION_SIGN * gyro_sub[:, :, AXES["roll"]].sum(axis=1) * self.physics_dt
        self._com_z = sd[:, -1, self.s_com[2]]

        q, dq = self.joint_state()
        ddq = (dq - self.dq_prev) / self.control_dt
        self.dq_prev = dq.copy()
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

        bad = ~np.isfinite(self.qpos).all(axis=1) | ~np.isfinite(self.qvel).all(axis=1)
        terminated = trunk_contact | bad
        length = self.episode_length_buf.numpy()
        time_out = (length >= self.episode_limit) & ~terminated
        done = terminated | time_out
        extras = {"time_outs": torch.from_numpy(time_out.copy()), "log": {}}
        done_ids = np.nonzero(done)[0]
        if len(done_ids):
            success = self.success(done_ids) & ~terminated[done_ids]
            keep = self.counted[done_ids]
            if keep.any():
                ids = done_ids[keep]
                self.completed.append(
                    {
                        "env_id": ids.copy(),
                        "success": success[keep],
                        "terminated": terminated[ids],
                        "command": self.command[ids].copy(),
                        "x": x[ids].copy(),
                        "h_final": h[ids].copy(),
                        "flight_time": self.flight_time[ids].copy(),
                        "alpha": self.episode_alpha[ids].copy(),
                        "return": self.episode_return[ids].copy(),
                    }
                )
            self._reset_envs(done_ids)
            self._com_z[done_ids] = self.standing_com_height
        for key in ("task", "task_stand", "ang", "collision", "termination", "joint_vel", "joint_acc"):
            extras["log"][f"/reward/{key}"] = float(terms[key].mean())
        self._obs = self._observations()
        return self._obs, torch.from_numpy(rew.astype(np.float32)), torch.from_numpy(done.copy()), extras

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
        return np.asarray(
            self.success_test.judge(
                self.task_target()[ids],
                self.task_variable()[ids],
                self.height()[ids],
                tilt(self.qpos[ids, 3:7]),
                self.flight_time[ids],
            ),
            dtype=bool,
        ).reshape(-1)

    def pop_completed(self) -> Dict[str, np.ndarray]:
        """Stats of the counted episodes finished since the last call, concatenated."""
        if not self.completed:
            return {}
        out = {k: np.concatenate([c[k] for c in self.completed]) for k in self.completed[0]}
        self.completed = []
        return out
