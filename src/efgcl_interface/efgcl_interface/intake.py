"""Taking what is queued on subscriptions at one executor wake-up, rather than one message a wake-up.

rclpy's executor rebuilds its wait set and walks its entities for every callback it runs: at 1000 sensor
messages a second that overhead was the largest share of the policy node's and the estimator's lockstep work
(py-spy, results/benchmarks.md). A node whose callback then takes the rest of the queue itself pays it once
per burst (a lockstep driver sends a control period's sensors in one go). Messages are handed over in the
order each subscription queued them, the subscriptions taken in turn one message at a time, so two streams
paired by stamp (joint states and IMU) arrive as they were sent.
"""

from __future__ import annotations

from typing import Callable, Sequence, Tuple

TAKE_LIMIT = 10_000  # messages taken at one wake-up, at most (the executor's other work is not starved)


def intake_node(node, suffix: str):
    """A node beside ``node`` (its name + ``suffix``, its namespace and context) for subscriptions that no executor
    spins: their messages are taken when the owner looks (take_one), and wake nothing meanwhile."""
    import rclpy

    return rclpy.create_node(
        node.get_name() + suffix,
        namespace=node.get_namespace(),
        context=node.context,
        enable_rosout=False,
        start_parameter_services=False,
    )


def take_one(sub):
    """The next message queued on ``sub`` (decoded, or bytes for a raw subscription), or None."""
    with sub.handle:
        taken = sub.handle.take_message(sub.msg_type, sub.raw)
    return None if taken is None else taken[0]


def drain_in_turn(streams: Sequence[Tuple[object, Callable]], limit: int = TAKE_LIMIT) -> int:
    """Hand every message queued on each (subscription, handler) to its handler, the subscriptions in turn
    one message at a time, until all are empty (or ``limit`` messages); how many were handed over."""
    handed = 0
    while handed < limit:
        progress = False
        for sub, handle in streams:
            msg = take_one(sub)
            if msg is not None:
                handle(msg)
                handed += 1
                progress = True
        if not progress:
            break
    return handed
