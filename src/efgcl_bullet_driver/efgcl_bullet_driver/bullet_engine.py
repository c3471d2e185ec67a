"""PyBullet KLEIYN: the shared driver model (efgcl_driver_shell.engine) on another physics engine, built from the
URDF of kleiyn_description alone (never the MJCF the students were trained on): Bullet's multibody with its
own contact model (a sequential-impulse LCP, not MuJoCo's soft convex contacts) and its own integrator. No
ROS here: ``bullet_driver.py`` is the thin shell.

What is Bullet's and what is ours (all of it measured against the URDF, see test/test_bullet_engine.py):
- Inertials come from the URDF (``URDF_USE_INERTIA_FROM_FILE``; otherwise Bullet recomputes them from the
  collision shapes). The gap's mass terms (mass_scale, link_mass_spread, payload) edit the URDF's
  <inertial> elements before loading, so a payload moves the base's centre of mass as it does in MuJoCo.
- The URDF's frame-only links (four feet, imu_link) have no <inertial>: Bullet would give each 1 kg (5 kg on
  an 18 kg robot); they get 1e-4 kg.
- The joints' Coulomb friction (URDF <dynamics friction>, MuJoCo's frictionloss): Bullet's multibody reads
  it from no URDF; here it is a velocity motor with target 0 and the friction as its force limit, Bullet's
  own constraint-based dry friction (stiction included). The viscous damping is a torque, -damping * dq.
- The motors' reflected rotor inertia (MJCF armature, 0.008 / 0.02 kg m^2) has no Bullet counterpart: a
  multibody joint has no armature, and inertia added to a link would also resist the link's rotation in
  the world (every leg's during a flip). The Bullet KLEIYN has none, and rotor_inertia_scale is a term it
  does not model.
- Foot and body friction: FOOT_FRICTION x friction_scale on every robot link against a floor of 1.0
  (Bullet multiplies the two; MuJoCo takes the larger, FOOT_FRICTION = FLOOR_FRICTION = 0.8).
- The accelerometer: Bullet has none; the specific force at the IMU (the base frame's origin) is the
  change of that point's world velocity over the last physics step, minus gravity, in the base frame.
"""

from __future__ import annotations

import os
import tempfile
import xml.etree.ElementTree as ET
from typing import List, Tuple

import numpy as np
from efgcl_driver_shell.engine import GRAVITY, Engine, RealityGap, payload_inertia, quat_to_matrix

from efgcl_interface.command import MotorCommand
from efgcl_interface.gaps import GAPS
from kleiyn_description import kinematics, robot, spec
from kleiyn_description.kinematics import quat_conjugate, quat_multiply


def _import_pybullet():
    """pybullet, without the build-time banner its C module writes to the process's stderr at import (a bad
    parameter must be one line on stderr, and the banner was a second)."""
    import sys

    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 2)
            import pybullet
    finally:
        os.dup2(saved, 2)
        os.close(saved)
    return pybullet


pb = _import_pybullet()

__all__ = ["BulletEngine", "MotorCommand", "RealityGap"]

FRAME_LINK_MASS = 1e-4  # kg of a URDF link without <inertial> (Bullet's default would be 1 kg)
FRAME_LINK_INERTIA = 1e-9  # kg m^2
SOLVER_ITERATIONS = 50


def _wxyz(xyzw) -> np.ndarray:
    x, y, z, w = xyzw
    return np.array([w, x, y, z])


def _matrix(xyzw) -> np.ndarray:
    return np.array(pb.getMatrixFromQuaternion(xyzw)).reshape(3, 3)


def _floats(text: str) -> np.ndarray:
    return np.array([float(v) for v in text.split()])


def gap_urdf(gap: RealityGap, rng: np.random.Generator) -> str:
    """kleiyn.urdf with the gap's mass terms applied to its <inertial> elements, and the frame-only links
    given a negligible one (one uniform draw per link with an inertial, in file order, for the spread)."""
    root = ET.fromstring(robot.urdf_path().read_text())
    for link in root.findall("link"):
        inertial = link.find("inertial")
        if inertial is None:
            inertial = ET.SubElement(link, "inertial")
            ET.SubElement(inertial, "origin", xyz="0 0 0", rpy="0 0 0")
            ET.SubElement(inertial, "mass", value=repr(FRAME_LINK_MASS))
            i = repr(FRAME_LINK_INERTIA)
            ET.SubElement(inertial, "inertia", ixx=i, ixy="0", ixz="0", iyy=i, iyz="0", izz=i)
            continue
        scale = gap.mass_scale
        if gap.link_mass_spread:
            scale *= rng.uniform(1.0 - gap.link_mass_spread, 1.0 + gap.link_mass_spread)
        mass_el, inertia_el, origin_el = inertial.find("mass"), inertial.find("inertia"), inertial.find("origin")
        mass = float(mass_el.get("value")) * scale
        diag = np.array([float(inertia_el.get(k)) for k in ("ixx", "iyy", "izz")]) * scale
        com = _floats(origin_el.get("xyz", "0 0 0"))
        if link.get("name") == robot.BASE_LINK and gap.payload_mass:
            if np.any(_floats(origin_el.get("rpy", "0 0 0"))) or any(
                float(inertia_el.get(k)) for k in ("ixy", "ixz", "iyz")
            ):
                raise ValueError("payload: the base link's inertia is rotated, which this model does not expect")
            mass, com, diag = payload_inertia(mass, com, diag, gap.payload_mass, np.asarray(gap.payload_offset, float))
        mass_el.set("value", repr(float(mass)))
        origin_el.set("xyz", " ".join(repr(float(v)) for v in com))
        for key, value in zip(("ixx", "iyy", "izz"), diag):
            inertia_el.set(key, repr(float(value)))
    return ET.tostring(root, encoding="unicode")


class BulletEngine(Engine):
    NAME = "PyBullet"
    SUPPORTED_GAPS = frozenset(GAPS) - {"rotor_inertia_scale"}

    def build(self) -> None:
        gap = self.gap
        self.client = pb.connect(pb.DIRECT)
        c = self.client
        pb.setGravity(0, 0, -GRAVITY, physicsClientId=c)
        pb.setTimeStep(self.physics_dt, physicsClientId=c)
        pb.setPhysicsEngineParameter(numSolverIterations=SOLVER_ITERATIONS, physicsClientId=c)
        plane = pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=c)
        self.ground = pb.createMultiBody(0, plane, physicsClientId=c)
        pb.changeDynamics(self.ground, -1, lateralFriction=1.0, restitution=0.0, physicsClientId=c)
        fd, path = tempfile.mkstemp(suffix=".urdf", prefix="kleiyn_gap_")
        try:
            with os.fdopen(fd, "w") as f:
                f.write(gap_urdf(gap, self.rng))
            flags = pb.URDF_USE_INERTIA_FROM_FILE | pb.URDF_MAINTAIN_LINK_ORDER
            self.body = pb.loadURDF(path, [0, 0, robot.STANDING_BASE_HEIGHT], flags=flags, physicsClientId=c)
        finally:
            os.unlink(path)
        b = self.body
        joint_of, link_of = {}, {robot.BASE_LINK: -1}
        for i in range(pb.getNumJoints(b, physicsClientId=c)):
            info = pb.getJointInfo(b, i, physicsClientId=c)
            joint_of[info[1].decode()] = i
            link_of[info[12].decode()] = i
        self.joint_idx = [joint_of[n] for n in robot.JOINT_NAMES]
        self.foot_idx = [link_of[f] for f in robot.FOOT_NAMES]
        self.links = list(range(pb.getNumJoints(b, physicsClientId=c)))
        for link in [-1] + self.links:
            pb.changeDynamics(
                b,
                link,
                lateralFriction=spec.FOOT_FRICTION * gap.friction_scale,
                restitution=0.0,
                linearDamping=0.0,
                angularDamping=0.0,
                jointDamping=0.0,
                physicsClientId=c,
            )
        self.masses = np.array([pb.getDynamicsInfo(b, link, physicsClientId=c)[0] for link in [-1] + self.links])
        # Bullet places the base at its inertial frame; the URDF's base frame is this far from it (base frame)
        self.base_inertial = np.asarray(pb.getDynamicsInfo(b, -1, physicsClientId=c)[3])
        joints = {j.name: j for j in spec.JOINTS}
        self.viscous = np.array([joints[n].damping for n in robot.JOINT_NAMES])
        self.dry_friction = np.array([joints[n].frictionloss for n in robot.JOINT_NAMES]) * gap.joint_friction_scale
        moving = [j for j in kinematics.urdf_joints() if j.type != "fixed"]
        # TF edges as rows of _link_states' frames (row 0 the base, row i + 1 Bullet's link i)
        self._tf_parent = np.array([link_of[j.parent] + 1 for j in moving])
        self._tf_child = np.array([link_of[j.child] + 1 for j in moving])
        self._tf_names = [(j.parent, j.child) for j in moving]
        self._joints_at = self._links_at = -1  # the step counts of the cached joint and link states

    def __del__(self):
        try:
            pb.disconnect(physicsClientId=self.client)
        except Exception:  # interpreter shutdown, or already disconnected
            pass

    # ------------------------------------------------------------ the engine's part
    def reset_physics(self, joint_offset: np.ndarray) -> None:
        c, b = self.client, self.body
        start = np.array([0.0, 0.0, robot.STANDING_BASE_HEIGHT]) + self.base_inertial
        pb.resetBasePositionAndOrientation(b, start.tolist(), [0, 0, 0, 1], physicsClientId=c)
        pb.resetBaseVelocity(b, [0, 0, 0], [0, 0, 0], physicsClientId=c)
        for j, q0 in zip(self.joint_idx, robot.DEFAULT_POSE + joint_offset):
            pb.resetJointState(b, j, float(q0), 0.0, physicsClientId=c)
        # the velocity motors of a URDF's joints: target 0, force limit the joint's dry friction (see above)
        pb.setJointMotorControlArray(
            b,
            self.joint_idx,
            pb.VELOCITY_CONTROL,
            targetVelocities=[0.0] * len(self.joint_idx),
            forces=self.dry_friction.tolist(),
            physicsClientId=c,
        )
        self._joints_at = self._links_at = -1
        self._v_prev = self._origin_velocity()
        self._specific_force = np.array([0.0, 0.0, GRAVITY])

    def true_joints(self) -> Tuple[np.ndarray, np.ndarray]:
        if self._joints_at != self.step_count:
            states = pb.getJointStates(self.body, self.joint_idx, physicsClientId=self.client)
            self._q = np.array([s[0] for s in states])
            self._dq = np.array([s[1] for s in states])
            self._joints_at = self.step_count
        return self._q, self._dq

    def apply_torque(self, tau: np.ndarray) -> None:
        _, dq = self.true_joints()
        pb.setJointMotorControlArray(
            self.body,
            self.joint_idx,
            pb.TORQUE_CONTROL,
            forces=(tau - self.viscous * dq).tolist(),
            physicsClientId=self.client,
        )

    def physics_step(self) -> None:
        pb.stepSimulation(physicsClientId=self.client)
        self._joints_at = self._links_at = -1
        v = self._origin_velocity()
        self._specific_force = (v - self._v_prev) / self.physics_dt + np.array([0.0, 0.0, GRAVITY])
        self._v_prev = v

    def _base(self):
        """URDF base frame: origin, w-x-y-z orientation, rotation matrix (base axes in world, columns)."""
        pos, xyzw = pb.getBasePositionAndOrientation(self.body, physicsClientId=self.client)
        R = _matrix(xyzw)
        return np.asarray(pos) - R @ self.base_inertial, _wxyz(xyzw), R

    def _origin_velocity(self) -> np.ndarray:
        """World velocity of the base frame's origin (Bullet reports its centre of mass's)."""
        v, w = pb.getBaseVelocity(self.body, physicsClientId=self.client)
        if not self.base_inertial.any():  # the nominal base: its centre of mass is its origin
            return np.asarray(v)
        _, _, R = self._base()
        return np.asarray(v) + np.cross(np.asarray(w), -R @ self.base_inertial)

    def true_origin_velocity(self) -> np.ndarray:
        return self._origin_velocity()

    def true_imu(self) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        _, quat, R = self._base()
        _, w = pb.getBaseVelocity(self.body, physicsClientId=self.client)
        return quat, R.T @ np.asarray(w), R.T @ self._specific_force

    def true_base_rate(self) -> np.ndarray:
        # the rate alone: ground_truth() also reads every link's state (the centre of mass), each physics step
        _, xyzw = pb.getBasePositionAndOrientation(self.body, physicsClientId=self.client)
        _, w = pb.getBaseVelocity(self.body, physicsClientId=self.client)
        return _matrix(xyzw).T @ np.asarray(w)

    def ground_truth(self):
        pos, quat, R = self._base()
        _, w = pb.getBaseVelocity(self.body, physicsClientId=self.client)
        return pos, quat, self._origin_velocity(), R.T @ np.asarray(w), self.com()

    def _link_states(self):
        """Of the current state, once per physics step: the links' centres of mass (n, 3) and URDF frames,
        positions (n + 1, 3) and w-x-y-z orientations (n + 1, 4), row 0 the base."""
        if self._links_at != self.step_count:
            states = pb.getLinkStates(self.body, self.links, computeForwardKinematics=True, physicsClientId=self.client)
            pos, quat, _ = self._base()
            self._link_com = np.array([s[0] for s in states])
            self._frame_pos = np.vstack([pos, [s[4] for s in states]])
            xyzw = np.array([s[5] for s in states])
            self._frame_quat = np.vstack([quat, xyzw[:, [3, 0, 1, 2]]])
            self._links_at = self.step_count
        return self._link_com, self._frame_pos, self._frame_quat

    def com(self) -> np.ndarray:
        link_com, _, _ = self._link_states()
        base = np.asarray(pb.getBasePositionAndOrientation(self.body, physicsClientId=self.client)[0])
        return (self.masses[0] * base + self.masses[1:] @ link_com) / self.masses.sum()

    def link_transforms(self) -> List[kinematics.Transform]:
        _, x, q = self._link_states()
        p, c = self._tf_parent, self._tf_child
        # all edges at once, as the MuJoCo engine does: R_parent^T (x_child - x_parent), q_parent^* q_child
        R = quat_to_matrix(q[p])
        rel_pos = np.einsum("nji,nj->ni", R, x[c] - x[p])
        rel_quat = quat_multiply(quat_conjugate(q[p]), q[c])
        out = [("world", robot.BASE_LINK, x[0].copy(), q[0].copy())]
        out += [(parent, child, rel_pos[n], rel_quat[n]) for n, (parent, child) in enumerate(self._tf_names)]
        return out

    def foot_positions(self) -> np.ndarray:
        _, x, _ = self._link_states()
        return x[[f + 1 for f in self.foot_idx]].copy()
