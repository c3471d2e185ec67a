"""One code path for numpy arrays and torch tensors (the array API standard, via ``array_api_compat``).

The observation, action, success and reward maps are written once against the array API: the policy
node and the CPU training env call them with numpy arrays, the MuJoCo Warp env with torch tensors on
its device (a GPU), where they run without leaving it. Plain Python numbers and lists count as numpy.
"""

from __future__ import annotations

import array_api_compat
import numpy as np
from array_api_compat import device, is_array_api_obj, is_torch_array

# numpy 2's own namespace is the array API's (asarray/empty with device=, astype, concat, acos, linalg.cross):
# numpy arrays get numpy itself, without array_api_compat's wrappers, which cost 3-6x per call on the policy
# node's single-state arrays (observation 119 us against 39 us)
NUMPY = np

__all__ = ["NUMPY", "device", "namespace", "to_host", "is_torch_array"]


def namespace(*values):
    """The array API namespace of the first array among ``values`` (numpy when there is none)."""
    for value in values:
        if isinstance(value, np.ndarray):
            return NUMPY
        if is_array_api_obj(value) and not isinstance(value, np.generic):
            return array_api_compat.array_namespace(value)
    return NUMPY


def to_host(value) -> np.ndarray:
    """A numpy array of ``value`` (copied from the device for a torch tensor; numpy arrays as they are)."""
    if is_torch_array(value):
        return value.detach().cpu().numpy()
    return np.asarray(value)
