"""What the gap vocabulary's payload term does to a body: one definition for the simulated drivers
(efgcl_driver_shell.engine, both engines) and the training env (efgcl_train.env, per env)."""

from __future__ import annotations

import numpy as np


def payload_inertia(mass, com, inertia_diag, payload, offset):
    """A body with a point mass rigidly added: its new mass, centre of mass and (diagonal) inertia about it,
    by the parallel-axis theorem, all in the body frame (off-diagonal terms of a small payload neglected).

    Batched over leading axes: ``mass`` and ``payload`` of shape (...), ``com``, ``inertia_diag`` and
    ``offset`` of shape (..., 3); numpy arrays or torch tensors (only operators are used)."""
    if not hasattr(mass, "shape"):
        mass = np.asarray(mass, dtype=np.float64)
    if not hasattr(payload, "shape"):
        payload = np.asarray(payload, dtype=np.float64)
    total = mass + payload
    c = (mass[..., None] * com + payload[..., None] * offset) / total[..., None]
    inertia = inertia_diag + 0.0
    for m_i, c_i in ((mass, com), (payload, offset)):
        d2 = (c_i - c) * (c_i - c)
        # the diagonal of m (|d|^2 I - d d^T): about each axis, the squared distance along the other two
        inertia = inertia + m_i[..., None] * (d2[..., 0:1] + d2[..., 1:2] + d2[..., 2:3] - d2)
    return total, c, inertia
