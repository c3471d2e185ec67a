"""The KLEIYN model: generated files, MJCF/URDF agreement, and physical behaviour."""

import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pytest

from efgcl_train.assist import f_jump
from kleiyn_description import generate, robot, spec


@pytest.fixture(scope="module")
def mj():
    return mujoco.MjModel.from_xml_path(str(robot.mjcf_path()))


@pytest.fixture(scope="module")
def urdf_mj():
    return mujoco.MjModel.from_xml_path(str(robot.urdf_path()))


def test_generated_files_are_up_to_date():
    for path, text in generate.outputs().items():
        assert path.read_text() == text, f"{path} is stale: run python -m kleiyn_description.generate"


def test_total_mass_is_18_kg(mj):
    assert mj.body_mass.sum() == pytest.approx(18.0, abs=1e-6)
    assert mj.nu == 13 and mj.nq == 7 + 13


def test_joint_names_and_actuators_in_policy_order(mj):
    assert len(robot.JOINT_NAMES) == 13
    assert [mj.actuator(i).name + "_joint" for i in range(mj.nu)] == list(robot.JOINT_NAMES)
    for i, name in enumerate(robot.JOINT_NAMES):
        act = mj.actuator(i)
        assert mj.joint(int(act.trnid[0])).name == name
        assert act.gainprm[0] == pytest.approx(robot.KP[i])
        assert -act.biasprm[2] == pytest.approx(robot.KD[i])
        assert act.forcerange[1] == pytest.approx(robot.TORQUE_LIMITS[i])


def _inertia_tensor(model, body_id):
    """World-aligned inertia tensor of a body about its com, in the body frame."""
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, model.body_iquat[body_id])
    rot = rot.reshape(3, 3)
    return rot @ np.diag(model.body_inertia[body_id]) @ rot.T


def test_urdf_and_mjcf_agree(mj, urdf_mj):
    # MuJoCo reads the URDF with a fixed base, so the floating base link is
    # fused into the world: its numbers are compared from the URDF text.
    root = ET.parse(robot.urdf_path()).getroot()
    base = root.find("link[@name='trunk_front']/inertial")
    assert float(base.find("mass").get("value")) == pytest.approx(mj.body("trunk_front").mass[0])
    inertia = base.find("inertia")
    assert [float(inertia.get(k)) for k in ("ixx", "iyy", "izz")] == pytest.approx(list(mj.body("trunk_front").inertia))
    moving = [b.name for b in spec.BODIES if b.parent]
    assert sorted(urdf_mj.body(i).name for i in range(1, urdf_mj.nbody)) == sorted(moving)
    for name in moving:
        a, b = mj.body(name), urdf_mj.body(name)
        assert a.mass[0] == pytest.approx(b.mass[0], abs=1e-9), name
        np.testing.assert_allclose(a.ipos, b.ipos, atol=1e-9, err_msg=name)
        np.testing.assert_allclose(_inertia_tensor(mj, a.id), _inertia_tensor(urdf_mj, b.id), atol=1e-9, err_msg=name)
        np.testing.assert_allclose(a.pos, b.pos, atol=1e-9, err_msg=name)
    assert urdf_mj.njnt == 13
    for name in robot.JOINT_NAMES:
        a, b = mj.joint(name), urdf_mj.joint(name)
        np.testing.assert_allclose(a.axis, b.axis, atol=1e-9, err_msg=name)
        np.testing.assert_allclose(a.range, b.range, atol=1e-9, err_msg=name)
        assert a.damping[0] == pytest.approx(b.damping[0]) and a.frictionloss[0] == pytest.approx(b.frictionloss[0])
    for joint in root.findall("joint[@type='revolute']"):
        j = next(s for s in spec.JOINTS if s.name == joint.get("name"))
        assert float(joint.find("limit").get("effort")) == pytest.approx(j.torque_limit)


def test_masses_follow_the_public_facts(mj):
    assert mj.body("FL_thigh").mass[0] == pytest.approx(1.28)
    assert mj.body("FL_scapula").mass[0] == pytest.approx(0.79)
    assert mj.body("FL_calf").mass[0] == pytest.approx(0.15)
    # the two halves' boxes span the quoted 0.76 m body length
    front, rear = mj.geom("trunk_front_collision"), mj.geom("trunk_rear_collision")
    rear_x = mj.body("trunk_rear").pos[0] + rear.pos[0]
    assert (front.pos[0] + front.size[0]) - (rear_x - rear.size[0]) == pytest.approx(0.76)
    assert mj.geom("FL_foot").size[0] == pytest.approx(0.019)


def test_fourteen_collision_links_have_touch_sensors(mj):
    assert len(robot.COLLISION_LINKS) == 14
    for link in robot.COLLISION_LINKS:
        assert mj.sensor(f"{link}_touch").type == mujoco.mjtSensor.mjSENS_TOUCH
        assert mj.geom(f"{link}_collision").bodyid == mj.body(link).id
    for name in ("imu_quat", "imu_gyro", "imu_acc"):
        assert mj.sensor(name).objid == mj.site("imu").id


def test_stands_under_pd_for_5_s(mj):
    data = mujoco.MjData(mj)
    mujoco.mj_resetDataKeyframe(mj, data, mj.key("stand").id)
    np.testing.assert_allclose(data.ctrl, robot.DEFAULT_POSE)
    for _ in range(int(1.0 / mj.opt.timestep)):  # let the PD sag settle
        mujoco.mj_step(mj, data)
    settled = data.qpos[:3].copy()
    tilt = []
    for _ in range(int(4.0 / mj.opt.timestep)):
        mujoco.mj_step(mj, data)
        z_axis = data.xmat[mj.body("trunk_front").id].reshape(3, 3)[:, 2]
        tilt.append(np.arccos(np.clip(z_axis[2], -1, 1)))
    assert data.qpos[2] > 0.28, "base sank: the legs do not carry 18 kg"
    assert np.linalg.norm(data.qpos[:2] - settled[:2]) < 0.01, "feet creep or the robot walks away"
    assert abs(data.qpos[2] - settled[2]) < 0.01
    assert max(tilt) < 0.1
    touch = {mj.sensor(f"{link}_touch").adr[0] for link in robot.COLLISION_LINKS}
    assert all(data.sensordata[i] == 0.0 for i in touch), "something other than the feet touches the floor"


@pytest.mark.parametrize("index", range(13))
def test_each_actuator_saturates_at_its_limit(mj, index):
    data = mujoco.MjData(mj)
    mujoco.mj_resetDataKeyframe(mj, data, 0)
    lo, hi = mj.actuator_ctrlrange[index]
    jid = int(mj.actuator_trnid[index, 0])
    for target, start, sign in ((hi, lo, 1.0), (lo, hi, -1.0)):
        data.qpos[mj.jnt_qposadr[jid]] = start
        data.qvel[:] = 0.0
        data.ctrl[index] = target
        mujoco.mj_forward(mj, data)
        assert data.actuator_force[index] == pytest.approx(sign * robot.TORQUE_LIMITS[index])
    # inside the linear range the servo is a plain PD: kp * error
    data.qpos[mj.jnt_qposadr[jid]] = 0.5 * (lo + hi)
    data.ctrl[index] = 0.5 * (lo + hi) + 0.1
    mujoco.mj_forward(mj, data)
    assert data.actuator_force[index] == pytest.approx(robot.KP[index] * 0.1, rel=1e-6)


@pytest.mark.parametrize("height", [0.1, 0.2, 0.3, 0.4])
def test_f_jump_lifts_a_free_robot_to_its_apex(mj, height):
    """The appendix's f_jump(h), split over the four scapulae for 0.1 s, on the
    robot with gravity and no floor: its centre of mass rises h (projectile)."""
    model = mujoco.MjModel.from_xml_path(str(robot.mjcf_path()))
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_forward(model, data)
    z0 = data.subtree_com[1, 2]
    force = f_jump(height, model.body_mass.sum(), 0.1) / 4
    scapulae = [model.body(n).id for n in robot.scapula_links()]
    apex = z0
    for step in range(int(1.5 / model.opt.timestep)):
        data.xfrc_applied[:] = 0.0
        if step * model.opt.timestep < 0.1 - 1e-9:
            for b in scapulae:
                data.xfrc_applied[b, 2] = force
        mujoco.mj_step(model, data)
        apex = max(apex, data.subtree_com[1, 2])
    assert apex - z0 == pytest.approx(height, abs=0.02)
