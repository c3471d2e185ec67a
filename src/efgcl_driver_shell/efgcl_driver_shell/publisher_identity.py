"""Who sent a command: the DDS identity (writer GID) of each message's publisher, as rmw gives it.

rclpy 7.1 (Jazzy) hands a subscription callback the message info without ``publisher_gid``, although rmw
fills it for every message taken. A driver that obeys one commander needs it, so the command subscription
is taken here through rcl's own ``rcl_take_serialized_message`` (ctypes on the librcl that rclpy loaded),
which returns the full ``rmw_message_info_t``; the bytes are deserialised by rclpy as usual. The GID is
the one ``Node.get_publishers_info_by_topic`` reports as ``endpoint_gid``, which names its node.

``PublisherAwareExecutor`` is rclpy's SingleThreadedExecutor whose take of such a subscription
(``take_with_publisher(subscription)``) calls its callback as ``callback(msg, sender)``, a ``Sender`` with the
writer's GID and its source timestamp (the sender's system clock when it published, ns): commands are still
delivered the moment they arrive, by the same wait set. A real-robot driver in C++ reads
``rmw_message_info_t::publisher_gid`` directly.
"""

from __future__ import annotations

import ctypes
from ctypes import POINTER, Structure, byref, c_bool, c_char_p, c_int64, c_size_t, c_uint8, c_uint64, c_void_p
from typing import NamedTuple

GID_SIZE = 16  # RMW_GID_STORAGE_SIZE in Jazzy's rmw (24 before Iron); checked against the graph's gids
RCL_RET_OK = 0
RCL_RET_SUBSCRIPTION_TAKE_FAILED = 401  # nothing to take


class Sender(NamedTuple):
    """Who sent a message, and when: the writer's GID and its source timestamp (ns, the sender's system clock)."""

    gid: bytes
    sent_ns: int


class _Allocator(Structure):
    _fields_ = [
        ("allocate", c_void_p),
        ("deallocate", c_void_p),
        ("reallocate", c_void_p),
        ("zero_allocate", c_void_p),
        ("state", c_void_p),
    ]


class _SerializedMessage(Structure):  # rcutils_uint8_array_t
    _fields_ = [
        ("buffer", c_void_p),
        ("buffer_length", c_size_t),
        ("buffer_capacity", c_size_t),
        ("allocator", _Allocator),
    ]


class _Gid(Structure):
    _fields_ = [("implementation_identifier", c_char_p), ("data", c_uint8 * GID_SIZE)]


class _MessageInfo(Structure):  # rmw_message_info_t
    _fields_ = [
        ("source_timestamp", c_int64),
        ("received_timestamp", c_int64),
        ("publication_sequence_number", c_uint64),
        ("reception_sequence_number", c_uint64),
        ("publisher_gid", _Gid),
        ("from_intra_process", c_bool),
    ]


def _loaded(name: str) -> ctypes.CDLL:
    """The copy of a ROS library this process already loaded (rclpy's), else the loader's."""
    with open("/proc/self/maps") as maps:
        for line in maps:
            path = line.split()[-1]
            if path.rsplit("/", 1)[-1].startswith(name + ".so"):
                return ctypes.CDLL(path)
    return ctypes.CDLL(name + ".so")


class IdentifiedTake:
    """Takes one serialised message with its publisher's GID from an rclpy subscription."""

    def __init__(self, msg_type):
        import rclpy  # noqa: F401  (loads librcl)
        from rclpy.serialization import deserialize_message

        self.msg_type = msg_type
        self._deserialize = deserialize_message
        rcl, rcutils = _loaded("librcl"), _loaded("librcutils")
        self._take = rcl.rcl_take_serialized_message
        self._take.argtypes = [c_void_p, POINTER(_SerializedMessage), POINTER(_MessageInfo), c_void_p]
        self._take.restype = ctypes.c_int
        rcutils.rcutils_get_default_allocator.restype = _Allocator
        self._allocator = rcutils.rcutils_get_default_allocator()
        self._buffer = _SerializedMessage()
        init = rcutils.rcutils_uint8_array_init
        init.argtypes = [POINTER(_SerializedMessage), c_size_t, POINTER(_Allocator)]
        if init(byref(self._buffer), 4096, byref(self._allocator)) != RCL_RET_OK:
            raise RuntimeError("could not allocate the serialised-message buffer")
        self._info = _MessageInfo()

    def __call__(self, subscription):
        """(message, its Sender), or None when nothing is waiting."""
        with subscription.handle:
            ret = self._take(subscription.handle.pointer, byref(self._buffer), byref(self._info), None)
        if ret == RCL_RET_SUBSCRIPTION_TAKE_FAILED:
            return None
        if ret != RCL_RET_OK:
            raise RuntimeError(f"rcl_take_serialized_message failed ({ret})")
        data = ctypes.string_at(self._buffer.buffer, self._buffer.buffer_length)
        info = self._info
        return self._deserialize(data, self.msg_type), Sender(
            bytes(info.publisher_gid.data), int(info.source_timestamp)
        )


DRAIN_LIMIT = 256  # messages an identified subscription's wake-up takes at most (then the executor's other work)


def take_with_publisher(subscription) -> None:
    """Mark an rclpy subscription to be taken with its publisher's GID by a PublisherAwareExecutor."""
    subscription.identified_take = IdentifiedTake(subscription.msg_type)


def gid_bytes(endpoint_gid) -> bytes:
    """A graph endpoint's GID (rclpy gives a list of ints) as the bytes a take reports."""
    gid = bytes(endpoint_gid)
    if len(gid) != GID_SIZE:
        raise RuntimeError(f"the middleware's GIDs have {len(gid)} bytes, not rmw Jazzy's {GID_SIZE}")
    return gid


def make_executor():
    """rclpy's SingleThreadedExecutor, with identified takes for the subscriptions marked so."""
    from rclpy.executors import SingleThreadedExecutor

    class PublisherAwareExecutor(SingleThreadedExecutor):
        def _take_subscription(self, sub):
            take = getattr(sub, "identified_take", None)
            if take is None:
                return super()._take_subscription(sub)
            taken = take(sub)
            if taken is None:
                return None
            # every message already queued, in one wake-up: one a wake-up fell behind a 500 Hz stream of another
            # node's commands, and a deep queue then delivered the commander's last ones 0.4 s late (a driver
            # that should have timed out into damping still held them, conformance in CI)
            batch = [taken]
            while len(batch) < DRAIN_LIMIT:
                more = take(sub)
                if more is None:
                    break
                batch.append(more)

            async def _execute():
                for one in batch:
                    sub.callback(*one)

            return _execute

    return PublisherAwareExecutor()
