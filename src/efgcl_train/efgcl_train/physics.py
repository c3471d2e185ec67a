"""Physics backends behind ``KleiynEnv``, chosen by ``EnvConfig.backend``:

- ``cpu`` (default): ``mujoco.batch.Batch``, native MuJoCo in float64 on the CPU cores.
- ``warp``: MuJoCo Warp (``mujoco_warp``), one world per env, on a GPU when warp sees one and on the
  CPU otherwise (slowly: it is there to check correctness on a machine without a GPU).

Both give the env the same things: per-env views of qpos, qvel, ctrl, xfrc_applied, xpos, xipos; the
per-env model fields the randomisation writes; a reset of chosen envs to the settled state; and a
rollout of ``nstep`` physics substeps that returns every substep's sensordata, (n, nstep, nsensordata).
The env's rewards and observations are numpy over these views. On a CPU device warp's arrays are the
numpy views themselves; on a GPU the views are host copies synchronised around each rollout (the env's
math is host numpy), which is the copy a device-resident env would remove.
"""

from __future__ import annotations

from typing import Dict

import mujoco
import mujoco.batch
import numpy as np

BACKENDS = ("cpu", "warp")
STATE_FIELDS = ("qpos", "qvel", "ctrl", "xfrc_applied", "xpos", "xipos")
# the model fields the randomisation sets per env
RANDOMIZED_FIELDS = (
    "geom_friction",
    "body_mass",
    "body_inertia",
    "actuator_gainprm",
    "actuator_biasprm",
    "actuator_forcerange",
)


def settle(model: mujoco.MjModel, seconds: float = 1.5) -> mujoco.MjData:
    """The initial state: the keyframe, settled under PD for ``seconds`` (kinematics and sensors computed)."""
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    for _ in range(int(seconds / model.opt.timestep)):
        mujoco.mj_step(model, data)
    mujoco.mj_forward(model, data)
    return data


class CpuPhysics:
    name = "cpu"

    def __init__(self, model: mujoco.MjModel, num_envs: int, settled: mujoco.MjData, nthread: int = 1):
        self.model, self.num_envs = model, num_envs
        self.batch = mujoco.batch.Batch(model, nsim=num_envs, nthread=nthread)
        for field in STATE_FIELDS:
            setattr(self, field, self.batch.bind(field))
        self.fields: Dict[str, np.ndarray] = {f: self.batch.expand(f) for f in RANDOMIZED_FIELDS}
        spec = mujoco.mjtState.mjSTATE_INTEGRATION  # what Batch.state holds
        self._settled = np.empty(mujoco.mj_stateSize(model, spec))
        mujoco.mj_getState(model, settled, self._settled, spec)
        self._out: Dict[str, np.ndarray] = {}

    def reset_to_settled(self, ids: np.ndarray) -> None:
        self.batch.state[ids] = self._settled

    def rollout(self, nstep: int) -> np.ndarray:
        out = self._out.get(nstep)
        if out is None:
            out = self._out[nstep] = np.empty((self.num_envs, nstep, self.model.nsensordata))
        return self.batch.rollout(nstep, record=("sensordata",), out={"sensordata": out})["sensordata"]


class WarpPhysics:
    name = "warp"

    def __init__(self, model: mujoco.MjModel, num_envs: int, settled: mujoco.MjData, device: str = ""):
        import mujoco_warp as mjw
        import warp as wp

        wp.config.quiet = True
        self.wp, self.mjw = wp, mjw
        self.model, self.num_envs = model, num_envs
        self.device = wp.get_device(device or None)
        with wp.ScopedDevice(self.device):
            self.m = mjw.put_model(model, batch_sizes={f: num_envs for f in RANDOMIZED_FIELDS})
            self.d = mjw.put_data(model, settled, nworld=num_envs)
            # the pristine settled worlds a reset copies from
            self._settled = {
                f: getattr(self.d, f).numpy()[0].copy()
                for f in ("qpos", "qvel", "act", "ctrl", "qacc_warmstart", "qfrc_applied", "xfrc_applied", "time")
            }
        self.host = self.device.is_cpu  # numpy views share warp's memory only on the CPU
        self._views = {}
        for field in STATE_FIELDS:  # (nworld, ...) numpy arrays; vec3 / spatial_vector as a last axis of 3 / 6
            self._views[field] = getattr(self.d, field).numpy()
            setattr(self, field, self._views[field])
        self.fields = {f: getattr(self.m, f).numpy() for f in RANDOMIZED_FIELDS}
        self._sensordata = {}

    def _to_device(self) -> None:
        if not self.host:  # on a GPU: copy the host views the env wrote back
            for field, view in {**self._views, **self.fields}.items():
                src = self.m if field in self.fields else self.d
                getattr(src, field).assign(view)

    def _from_device(self) -> None:
        if not self.host:
            for field, view in self._views.items():
                view[...] = getattr(self.d, field).numpy()

    def reset_to_settled(self, ids: np.ndarray) -> None:
        """The settled integration state (as CpuPhysics: time, qpos, qvel, act, ctrl, warm start, applied
        forces) in the worlds ``ids``."""
        for field in ("qpos", "qvel", "ctrl", "xfrc_applied"):
            self._views[field][ids] = self._settled[field]
        for field in ("time", "act", "qacc_warmstart", "qfrc_applied"):
            array = getattr(self.d, field)
            values = array.numpy()
            values[ids] = self._settled[field]
            if not self.host:
                array.assign(values)

    def rollout(self, nstep: int) -> np.ndarray:
        out = self._sensordata.get(nstep)
        if out is None:
            out = self._sensordata[nstep] = np.empty((self.num_envs, nstep, self.model.nsensordata))
        self._to_device()
        with self.wp.ScopedDevice(self.device):
            for k in range(nstep):
                self.mjw.step(self.m, self.d)
                out[:, k] = self.d.sensordata.numpy()
        self._from_device()
        return out


def make_physics(backend: str, model: mujoco.MjModel, num_envs: int, settled: mujoco.MjData, nthread=1, device=""):
    if backend == "cpu":
        return CpuPhysics(model, num_envs, settled, nthread)
    if backend == "warp":
        return WarpPhysics(model, num_envs, settled, device)
    raise ValueError(f"env.backend must be one of {list(BACKENDS)}, not {backend!r}")
