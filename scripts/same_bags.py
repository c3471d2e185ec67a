"""Whether two recordings hold the same data: every message of every topic, decoded and compared field by field
(floats exactly), except the topics that carry the wall clock or the log (/rosout, /diagnostics,
/policy/timing, /parameter_events). For changes that must keep every recorded value (issue 36).

Messages are matched by their header stamp (the driver's clock; the k-th message of a stamp with the k-th, so
a reset's repeated stamps match in order), and TF per publisher (frame set) by its first transform's stamp, so
what one recording holds and the other does not is counted, not compared: a run's end depends on when its tool
stopped the graph, TF is sent at a viewer's rate (tf_rate) that a change may lower, and the recorder can match
the policy's writers after its first command (seen between two runs of the same code). A topic without stamps
(/policy/state) is the same when one recording's messages end the other's.

    python scripts/same_bags.py A.mcap B.mcap       # a bag file or a split bag's folder each
Ends with RESULT lines; exit 0 when no message both hold differs, 1 when one does, 2 on bad input.
"""

import sys
from collections import Counter
from pathlib import Path

WALL_TOPICS = {"/rosout", "/diagnostics", "/policy/timing", "/parameter_events"}


def stream(topic: str, msg) -> str:
    """A topic, or for TF one stream per frame set: two nodes send /tf (the driver's links, the estimator's base),
    and how their messages interleave is the machine's timing, not data."""
    if hasattr(msg, "transforms") and msg.transforms:
        frames = ", ".join(t.child_frame_id for t in msg.transforms[:2])
        return f"{topic} ({frames}{', ...' if len(msg.transforms) > 2 else ''})"
    return topic


def stamp_of(msg):
    header = getattr(msg, "header", None)
    if header is None and getattr(msg, "transforms", None):
        header = msg.transforms[0].header
    if header is not None:
        return (header.stamp.sec, header.stamp.nanosec)
    clock = getattr(msg, "clock", None)  # rosgraph_msgs/Clock
    return (clock.sec, clock.nanosec) if clock is not None else None


def messages(path: Path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    from efgcl_recording.mcap_io import bag_files

    out = {}
    for f in bag_files(str(path)):
        with open(f, "rb") as fh:
            reader = make_reader(fh, decoder_factories=[DecoderFactory()])
            for _, channel, _, decoded in reader.iter_decoded_messages(log_time_order=False):
                if channel.topic not in WALL_TOPICS:
                    out.setdefault(stream(channel.topic, decoded), []).append(decoded)
    return out


def fields(msg, prefix=""):
    """(path, value) of every leaf of a decoded message."""
    if hasattr(msg, "__slots__") or hasattr(msg, "__dict__"):
        names = getattr(msg, "__slots__", None) or list(vars(msg))
        for name in names:
            yield from fields(getattr(msg, name), f"{prefix}.{name}" if prefix else name)
    elif isinstance(msg, (list, tuple)):
        for i, v in enumerate(msg):
            yield from fields(v, f"{prefix}[{i}]")
    else:
        yield prefix, msg


def keyed(msgs):
    seen = Counter()
    out = {}
    for m in msgs:
        s = stamp_of(m)
        out[(s, seen[s])] = m
        seen[s] += 1
    return out


def compare(ma, mb):
    """(compared, only in a, only in b, the first differing field or None)."""
    if ma and stamp_of(ma[0]) is None:  # no stamps: one sequence ends the other
        n = min(len(ma), len(mb))
        tail_a, tail_b = ma[len(ma) - n :], mb[len(mb) - n :]
        for i, (x, y) in enumerate(zip(tail_a, tail_b)):
            if list(fields(x)) != list(fields(y)):
                return n, len(ma) - n, len(mb) - n, f"message {i} from the end"
        return n, len(ma) - n, len(mb) - n, None
    da, db = keyed(ma), keyed(mb)
    common = [k for k in da if k in db]
    for k in common:
        fx, fy = list(fields(da[k])), list(fields(db[k]))
        if fx != fy:
            where = next((p for (p, v), (q, w) in zip(fx, fy) if p != q or v != w), "the fields")
            return len(common), len(da) - len(common), len(db) - len(common), f"stamp {k[0]} differs at {where}"
    return len(common), len(da) - len(common), len(db) - len(common), None


def main(argv) -> int:
    if len(argv) != 2 or not all(Path(a).exists() for a in argv):
        print("usage: same_bags.py A.mcap B.mcap (two recordings that exist)", file=sys.stderr)
        return 2
    a, b = (messages(Path(p)) for p in argv)
    differing, total = [], 0
    for topic in sorted(set(a) | set(b)):
        n, only_a, only_b, where = compare(a.get(topic, []), b.get(topic, []))
        total += n
        if only_a or only_b:
            print(f"{topic}: {n} compared, {only_a} only in the first, {only_b} only in the second")
        if where:
            differing.append(f"{topic}: {where}")
    for line in differing:
        print(line)
    print(f"{len(set(a) | set(b))} topics, {total} messages compared; {len(differing)} topics differ")
    print(f"RESULT messages_compared={total}")
    print(f"RESULT differing_topics={len(differing)}")
    return 0 if not differing else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
