"""TF messages (tf2_msgs/TFMessage) from transforms as data, for the nodes that publish /tf.

A transform is ``(parent frame, child frame, xyz, quaternion w-x-y-z)``, as
``kleiyn_description.kinematics`` makes them. The message types are imported when
a message is built, so this module loads without ROS (like ``topics.qos_profile``).
"""

from __future__ import annotations

from typing import Sequence

from .timebase import fill_stamp


def tf_message(transforms: Sequence, msg=None, frames_only: bool = False):
    """A TFMessage of the transforms; refilled in place when ``msg`` (built from the same frames) is given.
    ``frames_only``: set the frame names only (a message built once, filled at each sample)."""
    if msg is None:
        from geometry_msgs.msg import TransformStamped
        from tf2_msgs.msg import TFMessage

        msg = TFMessage(transforms=[TransformStamped() for _ in transforms])
        for t, (parent, child, _, _) in zip(msg.transforms, transforms):
            t.header.frame_id, t.child_frame_id = parent, child
    if not frames_only:
        for t, (_, _, xyz, q) in zip(msg.transforms, transforms):
            tr, r = t.transform.translation, t.transform.rotation
            tr.x, tr.y, tr.z = xyz.tolist() if hasattr(xyz, "tolist") else map(float, xyz)
            r.w, r.x, r.y, r.z = q.tolist() if hasattr(q, "tolist") else map(float, q)
    return msg


def stamp_all(msg, time_ns: int):
    """Every transform of the message stamped with one time (integer nanoseconds)."""
    for t in msg.transforms:
        fill_stamp(t.header.stamp, time_ns)
    return msg
