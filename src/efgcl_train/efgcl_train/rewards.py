"""The paper's shared reward (Appendix, Table "reward terms"), on batched arrays.

r = rho_task + rho_task * rho_stand + lambda_w * r_ang + r_common, with the same
weights for every task; only the target variable x_t and its scale s_x change.
All terms are multiplied by the control period (dt scaling): the -100
termination penalty becomes -2, which trained stably in prototypes here.
Array API code: numpy arrays (CPU env) or torch tensors on the warp env's device.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Dict

import numpy as np

from efgcl_interface.arrays import namespace


@dataclass(frozen=True)
class RewardWeights:
    stand_height_scale: float = 0.01  # exp(-h^2 / 0.01) [paper]
    stand_pose_scale: float = 0.25  # exp(-|q - q_stand|^2 / 0.25) [paper]
    # lambda_w is not given in the paper. 0.05 keeps a 3 rad/s wobble about a
    # non-target axis (-0.45) below the task terms (up to 3) [assumed].
    lambda_w: float = 0.05
    collision: float = -1.0  # per link in contact [paper]
    contact_threshold: float = 0.1  # N, f_z > 0.1 counts as contact [paper]
    termination: float = -100.0  # [paper]
    joint_vel: float = -5e-4  # [paper]
    joint_acc: float = -1e-7  # [paper]
    scale_by_dt: bool = True


def task_progress(x: np.ndarray, target: np.ndarray, s_x: float) -> np.ndarray:
    """rho_task = exp(-|x - x_target|^2 / s_x), in [0, 1]."""
    xp = namespace(x)
    return xp.exp(-xp.square(x - target) / s_x)


def standing(h: np.ndarray, q: np.ndarray, q_stand: np.ndarray, w: RewardWeights) -> np.ndarray:
    """rho_stand = exp(-h^2/0.01) + exp(-|q - q_stand|^2/0.25); h is the height error from standing."""
    xp = namespace(q)
    pose_err = xp.sum(xp.square(q - q_stand), axis=-1)
    return xp.exp(-xp.square(h) / w.stand_height_scale) + xp.exp(-pose_err / w.stand_pose_scale)


def angular_regularization(ang_vel: np.ndarray, non_target_axes: np.ndarray) -> np.ndarray:
    """r_ang = -sum of squared base rates about the axes that are not the task's."""
    xp = namespace(ang_vel)
    return -xp.sum(xp.square(ang_vel) * non_target_axes, axis=-1)


def compute(
    w: RewardWeights,
    dt: float,
    x: np.ndarray,
    x_target: np.ndarray,
    s_x: float,
    h: np.ndarray,
    q: np.ndarray,
    q_stand: np.ndarray,
    ang_vel: np.ndarray,
    non_target_axes: np.ndarray,
    link_contact_force: np.ndarray,
    terminated: np.ndarray,
    dq: np.ndarray,
    ddq: np.ndarray,
) -> Dict[str, np.ndarray]:
    """Every term (already weighted and dt-scaled) and their sum under 'total'."""
    xp = namespace(x)
    rho_task = task_progress(x, x_target, s_x)
    rho_stand = standing(h, q, q_stand, w)
    terms = {
        "task": rho_task,
        "task_stand": rho_task * rho_stand,
        "ang": w.lambda_w * angular_regularization(ang_vel, non_target_axes),
        "collision": w.collision * xp.sum(xp.astype(link_contact_force > w.contact_threshold, xp.float64), axis=-1),
        "termination": w.termination * xp.astype(terminated, xp.float64),
        "joint_vel": w.joint_vel * xp.sum(xp.square(dq), axis=-1),
        "joint_acc": w.joint_acc * xp.sum(xp.square(ddq), axis=-1),
    }
    scale = dt if w.scale_by_dt else 1.0
    terms = {k: v * scale for k, v in terms.items()}
    terms["total"] = sum(terms.values())
    return terms
