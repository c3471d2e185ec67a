"""Physics backends behind ``KleiynEnv``, chosen by ``EnvConfig.backend``:

- ``cpu`` (default): ``mujoco.batch.Batch``, native MuJoCo in float64 on the CPU cores; the env's arrays are
  numpy views of the batch.
- ``warp``: MuJoCo Warp (``mujoco_warp``), one world per env, on a GPU when warp sees one and on the
  CPU otherwise (slowly: it is there to check correctness on a machine without a GPU). The env's arrays are
  torch tensors that share warp's memory on its device (``wp.to_torch``, no copies), so the env's code
  (array API code, efgcl_interface.arrays) runs on that device and a step copies nothing to the host.

Both give the env the same things: ``xp`` (the array namespace) and ``device``; per-env views of qpos, qvel,
ctrl, xfrc_applied, xpos, xipos; the per-env model fields the randomisation writes; a reset of chosen envs
to the settled state; and a rollout of ``nstep`` physics substeps that returns every substep's sensordata,
(n, nstep, nsensordata).
"""

from __future__ import annotations

import contextlib
from typing import Dict

import mujoco
import mujoco.batch
import numpy as np

from efgcl_interface.arrays import NUMPY

BACKENDS = ("cpu", "warp")
STATE_FIELDS = ("qpos", "qvel", "ctrl", "xfrc_applied", "xpos", "xipos")
# the integration state a reset restores (mjSTATE_INTEGRATION: what CpuPhysics's Batch.state holds)
RESET_FIELDS = ("time", "qpos", "qvel", "act", "ctrl", "qacc_warmstart", "qfrc_applied", "xfrc_applied")
# the model fields the randomisation sets per env
RANDOMIZED_FIELDS = (
    "geom_friction",
    "body_mass",
    "body_inertia",
    "actuator_gainprm",
    "actuator_biasprm",
    "actuator_forcerange",
    "dof_armature",
    "body_ipos",
    "dof_frictionloss",
)


def settle(model: mujoco.MjModel, seconds: float = 1.5, control=None) -> mujoco.MjData:
    """The initial state: the keyframe, settled under PD for ``seconds`` (kinematics and sensors computed).
    ``control(data, step)``: sets the controls before each physics step (torque motors' PD); None: the
    keyframe's controls (position servos' targets)."""
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    for step in range(int(round(seconds / model.opt.timestep))):
        if control is not None:
            control(data, step)
        mujoco.mj_step(model, data)
    mujoco.mj_forward(model, data)
    return data


class CpuPhysics:
    name = "cpu"
    xp = NUMPY
    device = "cpu"
    synchronize = False  # (a rollout on the CPU returns finished anyway)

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
        import array_api_compat.torch as xp_torch
        import mujoco_warp as mjw
        import torch
        import warp as wp

        wp.config.quiet = True
        self.wp, self.mjw, self.xp = wp, mjw, xp_torch
        self.model, self.num_envs = model, num_envs
        self.warp_device = wp.get_device(device or None)
        self.device = str(wp.device_to_torch(self.warp_device))  # the torch name of the same device
        with wp.ScopedDevice(self.warp_device):
            self.m = mjw.put_model(model, batch_sizes={f: num_envs for f in RANDOMIZED_FIELDS})
            self.d = mjw.put_data(model, settled, nworld=num_envs)
        # zero-copy torch views of warp's arrays (vec3 / spatial_vector fields get a last axis of 3 / 6)
        for field in STATE_FIELDS:
            setattr(self, field, wp.to_torch(getattr(self.d, field)))
        self.fields = {f: wp.to_torch(getattr(self.m, f)) for f in RANDOMIZED_FIELDS}
        # a reset copies the pristine settled world (all worlds start from it) into the chosen ones
        self._reset_views = {f: wp.to_torch(getattr(self.d, f)) for f in RESET_FIELDS if getattr(self.d, f).size}
        self._settled = {f: view[0].clone() for f, view in self._reset_views.items()}
        self._sensordata = wp.to_torch(self.d.sensordata)
        self._out = {}
        # on a GPU warp launches on torch's current stream, so torch's reads of its results are ordered after them
        self._stream = wp.stream_from_torch(self.device) if self.warp_device.is_cuda else None
        self._torch = torch
        # GPU work is asynchronous: a benchmark that times the rollout sets this so the rollout returns finished
        self.synchronize = False

    def reset_to_settled(self, ids) -> None:
        """The settled integration state (as CpuPhysics: time, qpos, qvel, act, ctrl, warm start, applied
        forces) in the worlds ``ids``."""
        for field, view in self._reset_views.items():
            view[ids] = self._settled[field]

    def rollout(self, nstep: int):
        out = self._out.get(nstep)
        if out is None:
            shape = (self.num_envs, nstep, self.model.nsensordata)
            out = self._out[nstep] = self._torch.empty(shape, dtype=self._sensordata.dtype, device=self.device)
        stream = self.wp.ScopedStream(self._stream) if self._stream is not None else contextlib.nullcontext()
        with self.wp.ScopedDevice(self.warp_device), stream:
            for k in range(nstep):
                self.mjw.step(self.m, self.d)
                out[:, k] = self._sensordata
            if self.synchronize:
                self.wp.synchronize_device(self.warp_device)
        return out


def make_physics(backend: str, model: mujoco.MjModel, num_envs: int, settled: mujoco.MjData, nthread=1, device=""):
    if backend == "cpu":
        return CpuPhysics(model, num_envs, settled, nthread)
    if backend == "warp":
        return WarpPhysics(model, num_envs, settled, device)
    raise ValueError(f"env.backend must be one of {list(BACKENDS)}, not {backend!r}")
