"""An excitation motion for identification, as an artifact the policy node plays like any student.

    ros2 run efgcl_tools excitation --out policies/excitation.pt [--squat-amplitude 0.12] [--duration 8] [--force]

The robot stands and moves its joints slowly, every foot on the ground: a squat (each leg's thigh by +a and its
calf by -2a, which keeps the foot under the hip), a sway of the scapulae and a twist of the waist, each a sine at
its own frequency, faded in and out. Why this motion: a joint's dry friction is a torque of fixed size against
its velocity (0.05 Nm nominal). In a jump or a flip it is lost among 10-25 Nm of motion torques (identify's
calibration draws missed it by up to 84 %); in a slow motion the joints' torques are the robot's weight, the same
going down as coming up, and the friction is the difference between the two strokes. It is the third recording of
an identification (results/identify.md says which recording identifies which term).

The motion is a function of the time since the policy started, which the observation carries as
tau(t) = (t / tau_lambda)^3 / (1 + (t / tau_lambda)^3): the module inverts it. Everything else (the stand-up,
READY, the tilt limits, the e-stop, HOLD after ``episode_length_s``) is the policy node's, as for a student. Its
success test is a Jump's with a target rise of 0 and no flight: the robot still stands upright, within 0.1 m of
its height, when the motion ends.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Dict, List

import torch

from efgcl_interface.artifact import save_artifact
from efgcl_interface.policy import conventions, interface_for
from efgcl_interface.success import SuccessTest
from kleiyn_description import robot

TASK = "excitation"
# the deployment conventions of the students (efgcl_train's env and tasks): an excitation is played by the same node;
# the control period is the robot description's
TAU_LAMBDA = 1.0
ACTION_SCALE = 0.5
ACTION_CLIP = 3.0
HISTORY = 5
EXCITATION_PD_RATE_HZ = 200.0


def motion_defaults() -> Dict[str, float]:
    """The motion's settings (rad, Hz, s): slow enough that the joints' torques are quasi-static, large enough
    that every leg joint and the waist reverse direction several times."""
    return {
        "squat_amplitude": 0.12,
        "squat_hz": 0.4,
        "sway_amplitude": 0.06,
        "sway_hz": 0.35,
        "waist_amplitude": 0.2,
        "waist_hz": 0.3,
        "duration": 8.0,
        "ramp": 1.0,
    }


def joint_roles() -> Dict[str, List[int]]:
    """Indices of the joints each part of the motion moves, in the robot's joint order."""
    names = list(robot.JOINT_NAMES)
    return {
        role: [i for i, n in enumerate(names) if n.endswith(f"{role}_joint")]
        for role in ("scapula", "thigh", "calf", "waist")
    }


class ExcitationMotion(torch.nn.Module):
    """Stacked observations (N, obs_dim) -> actions (N, 13): the motion's joint offsets at the time the last
    observation's tau encodes, divided by the action scale."""

    def __init__(self, frame_dim: int, tau_index: int, settings: Dict[str, float]):
        super().__init__()
        roles = joint_roles()
        n = robot.NUM_JOINTS
        self.frame_dim = int(frame_dim)
        self.tau_index = int(tau_index)
        self.tau_lambda = float(TAU_LAMBDA)
        self.duration = float(settings["duration"])
        self.ramp = float(settings["ramp"])
        self.frequencies = [float(settings["squat_hz"]), float(settings["sway_hz"]), float(settings["waist_hz"])]
        # (3, joints): the offset of each joint per unit of each of the three sines, in action units
        shape = torch.zeros(3, n, dtype=torch.float64)
        for i in roles["thigh"]:
            shape[0, i] = settings["squat_amplitude"]
        for i in roles["calf"]:
            shape[0, i] = -2.0 * settings["squat_amplitude"]
        for i in roles["scapula"]:
            shape[1, i] = settings["sway_amplitude"]
        for i in roles["waist"]:
            shape[2, i] = settings["waist_amplitude"]
        self.register_buffer("shape", shape / ACTION_SCALE)

    def forward(self, obs_history: torch.Tensor) -> torch.Tensor:
        tau = obs_history[:, obs_history.shape[1] - self.frame_dim + self.tau_index].to(torch.float64)
        tau = torch.clamp(tau, 0.0, 1.0 - 1e-9)
        t = self.tau_lambda * torch.pow(tau / (1.0 - tau), 1.0 / 3.0)
        # a smooth fade in and out, so that no joint starts or stops with a step in its target's speed
        fade_in = torch.clamp(t / self.ramp, 0.0, 1.0)
        fade_out = torch.clamp((self.duration - t) / self.ramp, 0.0, 1.0)
        envelope = (0.5 - 0.5 * torch.cos(math.pi * fade_in)) * (0.5 - 0.5 * torch.cos(math.pi * fade_out))
        waves = torch.stack([torch.sin(2.0 * math.pi * f * t) for f in self.frequencies], dim=1)
        return ((waves * envelope.unsqueeze(1)) @ self.shape).to(torch.float32)


def build_interface(settings: Dict[str, float]):
    description = robot.description()
    success = SuccessTest("jump_height", target_tol=0.1, landing_tol=0.1, min_flight_time=0.0).to_dict()
    # a slow motion needs no fast PD loop: the slowest the servo-trained students were trained with
    conv = conventions("none: an excitation takes no command (0)", EXCITATION_PD_RATE_HZ, {})
    conv["excitation"] = dict(settings)
    iface = interface_for(
        description,
        TASK,
        "none",
        (0.0, 0.0),
        1.0,
        ACTION_SCALE,
        ACTION_CLIP,
        robot.CONTROL_DT,
        TAU_LAMBDA,
        float(settings["duration"]),
        success=success,
        conventions=conv,
    )
    iface.history_length = HISTORY
    return iface


def write(out: Path, settings: Dict[str, float]) -> None:
    iface = build_interface(settings)
    frame = iface.obs_dim // iface.history_length
    offset = 0
    for name, size, _ in iface.obs_layout:
        if name == "tau":
            tau_index = offset
        offset += int(size)
    module = ExcitationMotion(frame, tau_index, settings)
    save_artifact(module, iface, str(out), {"excitation": dict(settings), "trained": False})


def check(settings: Dict[str, float]) -> None:
    """Refuse settings the node would not play safely or that identify nothing; one line each."""
    for name, v in settings.items():
        if not math.isfinite(v) or v < 0:
            raise ValueError(f"--{name.replace('_', '-')} {v:g}: must be a finite number >= 0")
    if not 0.0 < settings["squat_amplitude"] <= 0.25:
        raise ValueError(f"--squat-amplitude {settings['squat_amplitude']:g}: must be in (0, 0.25] rad")
    if settings["sway_amplitude"] > 0.15 or settings["waist_amplitude"] > 0.4:
        raise ValueError("--sway-amplitude must be <= 0.15 rad and --waist-amplitude <= 0.4 rad")
    for name in ("squat_hz", "sway_hz", "waist_hz"):
        if not 0.05 <= settings[name] <= 1.0:
            raise ValueError(f"--{name.replace('_', '-')} {settings[name]:g}: must be in [0.05, 1] Hz (slow motion)")
    if not 2 * settings["ramp"] <= settings["duration"] <= 30.0:
        raise ValueError(f"--duration {settings['duration']:g}: must be in [2 x ramp, 30] s")


def main(argv=None) -> int:
    defaults = motion_defaults()
    parser = argparse.ArgumentParser(prog="excitation", description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, help="the artifact to write (.pt)")
    parser.add_argument("--force", action="store_true", help="replace an existing --out")
    for name, value in defaults.items():
        parser.add_argument(f"--{name.replace('_', '-')}", type=float, default=value, help=f"default {value:g}")
    args = parser.parse_args(argv)
    settings = {name: float(getattr(args, name)) for name in defaults}
    out = Path(args.out)
    try:
        check(settings)
        if out.suffix != ".pt":
            raise ValueError(f"--out {out}: an excitation is written as TorchScript (.pt)")
        if out.exists() and not args.force:
            raise ValueError(f"--out {out} exists: pass --force to replace it")
    except ValueError as exc:
        print(f"excitation: {exc}", file=sys.stderr)
        return 2
    write(out, settings)
    print(f"[excitation] wrote {out}: {settings['duration']:g} s, squat {settings['squat_amplitude']:g} rad")
    return 0


if __name__ == "__main__":
    sys.exit(main())
