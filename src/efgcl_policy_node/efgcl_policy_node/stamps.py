"""Header stamps as seconds (one definition for the node, the conformance check and the log analysis)."""


def stamp_seconds(stamp) -> float:
    """A builtin_interfaces/Time (or anything with .sec and .nanosec) in seconds."""
    return stamp.sec + stamp.nanosec * 1e-9
