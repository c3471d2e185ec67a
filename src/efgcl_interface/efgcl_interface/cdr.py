"""Messages published as their serialised bytes, refilled in place: the hot path of a lockstep graph.

rclpy's ``publish(msg)`` converts the Python message to its C form and serialises it at every call: 9 us for a
JointState, 16 us for an Odometry, 134 us for a TFMessage of 20 transforms (2026-12-24, 2-core VM, no reader),
where ``publish(bytes)`` costs 2.6 us whatever the message. The driver and the estimator send the same
messages over and over with only their numbers changed (frame names, joint names and lengths never change),
so a ``CdrTemplate`` serialises the message once (rclpy.serialization, the rmw's own CDR) and learns where each
of its numbers lies in those bytes; a sample then writes its numbers into the bytes and publishes them.
The bytes are the ones ``serialize_message`` gives for the same values (src/efgcl_interface/test/test_cdr.py
holds them equal for every template the nodes use), so readers, recordings and verdicts see the same data.

Where the numbers lie is found by serialising the message with a distinct sentinel in each numeric slot and
finding each sentinel's bytes (each exactly once); the layout holds while no string or sequence length
changes, which the nodes never do after building their messages.
"""

from __future__ import annotations

import re
from typing import List, Sequence, Tuple

import numpy as np

from .timebase import split_ns

_DOUBLE_SENTINEL = 0x7FE5A5A500000000  # finite doubles near 1e308 whose low 32 bits count the slots
_SEC_SENTINEL, _NANOSEC_SENTINEL = 0x5A5A0000, 0x3A5A0000  # a stamp's (sec, nanosec) pattern, per stamp
_PART = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)(?:\[(\d+)\])?$")
ENCAPSULATION = 4  # CDR's header; the payload's alignment counts from after it


def vector_fields(prefix: str, axes: str = "xyz") -> List[str]:
    """The float64 fields of a geometry_msgs vector ('prefix.x', ...) or, with axes 'wxyz', a quaternion."""
    return [f"{prefix}.{a}" for a in axes]


def transform_fields(prefix: str) -> List[str]:
    """A geometry_msgs/Transform's numbers: translation x-y-z, rotation w-x-y-z."""
    return vector_fields(f"{prefix}.translation") + vector_fields(f"{prefix}.rotation", "wxyz")


# nav_msgs/Odometry's pose and twist: position, orientation w-x-y-z, linear, angular (covariances not included)
ODOMETRY_FIELDS = (
    vector_fields("pose.pose.position")
    + vector_fields("pose.pose.orientation", "wxyz")
    + vector_fields("twist.twist.linear")
    + vector_fields("twist.twist.angular")
)


def _walk(msg, path: str) -> Tuple[object, str]:
    """The object holding the field ``path`` ('pose.pose.position.x', 'transforms[3].header.stamp') and its name."""
    *parents, last = path.split(".")
    obj = msg
    for part in parents:
        m = _PART.match(part)
        if m is None:
            raise ValueError(f"field path {path!r}: {part!r} is not a field name")
        obj = getattr(obj, m.group(1))
        if m.group(2) is not None:
            obj = obj[int(m.group(2))]
    if _PART.match(last) is None or "[" in last:
        raise ValueError(f"field path {path!r}: the last part must name a field")
    return obj, last


class CdrTemplate:
    """One message's serialised bytes and the offsets of its ``doubles`` (float64 fields, or float64 arrays and
    sequences, by path, in the order ``set`` takes their values) and of its ``stamps`` (builtin_interfaces/Time
    fields, all given one time by ``set``). ``msg`` is used once, to learn the layout; build it with every
    string and sequence length it will have."""

    def __init__(self, msg, doubles: Sequence[str], stamps: Sequence[str] = ("header.stamp",)):
        from rclpy.serialization import serialize_message

        self.type = type(msg)
        sizes: List[int] = []
        k = 0
        for path in doubles:
            obj, name = _walk(msg, path)
            value = getattr(obj, name)
            n = len(value) if hasattr(value, "__len__") else None
            bits = np.arange(k, k + (n or 1), dtype=np.uint64) | np.uint64(_DOUBLE_SENTINEL)
            sentinels = bits.view(np.float64)
            setattr(obj, name, sentinels.tolist() if n is not None else float(sentinels[0]))
            sizes.append(n or 1)
            k += n or 1
        for j, path in enumerate(stamps):
            obj, name = _walk(msg, path)
            stamp = getattr(obj, name)
            stamp.sec, stamp.nanosec = _SEC_SENTINEL + j, _NANOSEC_SENTINEL + j
        data = serialize_message(msg)
        self.size = k
        self.buf = bytearray(data)
        double_at = [
            self._find(data, int(b).to_bytes(8, "little"), 8, f"double {i}")
            for i, b in enumerate(np.arange(k, dtype=np.uint64) | np.uint64(_DOUBLE_SENTINEL))
        ]
        stamp_at = [
            self._find(
                data,
                (_SEC_SENTINEL + j).to_bytes(4, "little") + (_NANOSEC_SENTINEL + j).to_bytes(4, "little"),
                4,
                f"stamp {path}",
            )
            for j, path in enumerate(stamps)
        ]
        self._f8 = np.frombuffer(self.buf, dtype="<f8", offset=ENCAPSULATION, count=(len(data) - ENCAPSULATION) // 8)
        self._u4 = np.frombuffer(self.buf, dtype="<u4", count=len(data) // 4)
        self._double_index = np.array([(o - ENCAPSULATION) // 8 for o in double_at], dtype=np.intp)
        self._sec_index = np.array([o // 4 for o in stamp_at], dtype=np.intp)
        self._f8[self._double_index] = 0.0
        self._u4[self._sec_index] = 0
        self._u4[self._sec_index + 1] = 0

    @staticmethod
    def _find(data: bytes, pattern: bytes, align: int, what: str) -> int:
        at = data.find(pattern)
        if at < 0 or data.find(pattern, at + 1) >= 0 or (at - ENCAPSULATION) % align:
            raise ValueError(f"CdrTemplate: {what} not found once at an aligned offset in the serialised message")
        return at

    def set(self, values, stamp_ns: int = None) -> bytes:
        """Write the doubles (``size`` of them, in the template's order; None: none) and, given, every stamp; the
        bytes to publish."""
        if values is not None:
            self._f8[self._double_index] = values
        if stamp_ns is not None:
            sec, nanosec = split_ns(stamp_ns)
            self._u4[self._sec_index] = sec
            self._u4[self._sec_index + 1] = nanosec
        return bytes(self.buf)

    def message(self):
        """The message these bytes hold (for tests and for the odd reader; not on the hot path)."""
        from rclpy.serialization import deserialize_message

        return deserialize_message(bytes(self.buf), self.type)


def header_stamp_ns(data: bytes) -> int:
    """The stamp of a serialised message that begins with a std_msgs/Header (its first field), in ns: a reader
    that needs only the stamp (the lockstep driver waiting for the estimate) need not deserialise the rest."""
    sec, nanosec = np.frombuffer(data, dtype="<i4", count=2, offset=ENCAPSULATION).tolist()
    return sec * 1_000_000_000 + (nanosec & 0xFFFFFFFF)
