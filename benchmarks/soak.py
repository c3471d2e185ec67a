"""Soak run (printed and written to results/, never asserted): the sim bridge at 1 kHz physics / 500 Hz
sensors on the wall clock, the policy node cycling PASSIVE -> STAND_UP -> READY -> RUNNING -> HOLD (a
/policy/reset after each motion) with the Jump student, and the recorder, for --minutes (default 10). A FAULT
(a stall past the stale-sensor limit, a fall) is counted with its reason from the policy node's log, and
followed by /sim/reset and /policy/reset: a fallen robot is stood up again.

    python benchmarks/soak.py [--minutes 10] [--out results/soak]

Reports per topic messages recorded against published (the bridge's sensors are counted from their
stamps, which advance by exactly one sensor period; /joint_commands against the count the policy node prints
at exit: the difference bounds what the recorder lost, as it also holds the commands published before the
recorder's subscription matched; the 20 ms ticks the recorded stamps span, less the recorded commands, are
ticks the timer skipped under load or commands lost), RSS of each process every 10 s (growth after a 60 s warm-up), and the policy's
period p99 over the RUNNING phases. Ends with `RESULT` lines.
"""

import argparse
import json
import os
import re
import sys
import time
from pathlib import Path

import numpy as np
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from std_msgs.msg import String
from std_srvs.srv import Trigger

ROOT = Path(os.environ.get("EFGCL_ROOT", Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(ROOT / "tests"))
from ros_harness import Proc, RosTestNode, next_domain  # noqa: E402

WARM_UP_S = 60.0


def rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


def main():
    from efgcl_policy_node import processes

    processes.exit_on_sigterm()  # a timeout's SIGTERM stops the nodes this benchmark started
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=10.0)
    parser.add_argument("--out", default=str(ROOT / "results" / "soak"))
    parser.add_argument(
        "--policy-nice", type=int, default=0, help="run the policy node under `nice -n N` (< 0: before the others)"
    )
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    bag = Path("/tmp") / f"soak_{os.getpid()}.mcap"
    domain = next_domain()
    procs = {
        "mcap_recorder": Proc("efgcl_policy_node", "mcap_recorder", domain, {"output": str(bag)}),
        "sim_bridge": Proc("efgcl_sim_bridge", "sim_bridge", domain),
        "policy_node": Proc(
            "efgcl_policy_node",
            "policy_node",
            domain,
            {"policy": str(ROOT / "policies" / "jump_student.pt"), "auto_start": True, "command": 0.25},
            prefix=["nice", "-n", str(args.policy_nice)] if args.policy_nice else None,
        ),
    }
    tn = RosTestNode(domain, "efgcl_soak")
    state, periods_p99, cycles = [None], [], [0]
    tn.node.create_subscription(String, "/policy/state", lambda m: state.__setitem__(0, m.data), 10)
    diag = tn.policy_diagnostics()
    reset = tn.node.create_client(Trigger, "/policy/reset")
    sim_reset = tn.node.create_client(Trigger, "/sim/reset")
    tn.spin_until(lambda: reset.service_is_ready() and sim_reset.service_is_ready(), 60, "the reset services")
    faults = []  # s since the start
    rss = {name: [] for name in procs}
    t0 = time.monotonic()
    end = t0 + args.minutes * 60.0
    next_sample = t0
    print(f"[soak] {args.minutes:.1f} min, recording to {bag}", flush=True)
    while time.monotonic() < end:
        tn.spin_for(0.05)
        now = time.monotonic()
        if now >= next_sample:
            for name, proc in procs.items():
                rss[name].append((now - t0, rss_mb(proc.popen.pid)))
            next_sample += 10.0
            print(
                f"[soak] {now - t0:5.0f} s  cycles {cycles[0]:3d}  "
                + "  ".join(f"{n} {v[-1][1]:.0f} MB" for n, v in rss.items()),
                flush=True,
            )
        # the state is cleared before a reset, not set after it: the node publishes its new states while the
        # reset is answered (PASSIVE at once, perhaps a FAULT), and overwriting one of them lost a latched FAULT
        if state[0] == "HOLD":
            if "period_ms_p99" in diag:
                periods_p99.append(float(diag["period_ms_p99"]))
            state[0] = None
            future = reset.call_async(Trigger.Request())
            tn.spin_until(future.done, 10, "the policy reset")
            cycles[0] += 1
        elif state[0] == "FAULT":
            faults.append(round(now - t0, 1))
            print(f"[soak] FAULT at {now - t0:.0f} s: resetting the sim, then the policy node", flush=True)
            state[0] = None
            # the sim first: a fallen robot is upright again before the policy node stands it up
            for client, what in ((sim_reset, "the sim reset"), (reset, "the policy reset")):
                future = client.call_async(Trigger.Request())
                tn.spin_until(future.done, 10, what)
    for name in ("policy_node", "sim_bridge", "mcap_recorder"):
        procs[name].stop(timeout=60)
    tn.close()
    # the policy node says at exit how many commands it published
    policy_log = procs["policy_node"].output()
    said = re.findall(r"policy_node: (\d+) commands published", policy_log)
    commands_published = int(said[-1]) if said else -1
    fault_reasons = re.findall(r"state FAULT: (.*?) \(node time", policy_log)

    stamps = {}
    with open(bag, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, _, msg in reader.iter_decoded_messages(
            topics=["/joint_states", "/imu/data", "/joint_commands"]
        ):
            st = msg.header.stamp
            stamps.setdefault(channel.topic, []).append(st.sec * 10**9 + st.nanosec)
    result = {
        "minutes": args.minutes,
        "policy_nice": args.policy_nice,
        "cycles": cycles[0],
        "faults": {"at_s": faults, "reasons": fault_reasons},
        "topics": {},
        "rss_mb": rss,
    }
    for topic in ("/joint_states", "/imu/data"):  # best effort: published = stamps spanned at 2 ms
        v = np.asarray(stamps[topic])
        # a /sim/reset (after a FAULT) restarts the sim clock: count the span of each run of rising stamps
        segments = np.split(v, np.nonzero(np.diff(v) < 0)[0] + 1)
        expected = sum(int(round((seg.max() - seg.min()) / 2_000_000)) + 1 for seg in segments)
        result["topics"][topic] = {"recorded": len(v), "published": expected, "lost": expected - len(v)}
    # commands (reliable): the node's own count is the truth. Not recorded = lost by the recorder, or published
    # before its subscription matched (DDS volatile durability: a late reader gets none). A late timer skips
    # ticks (rclpy schedules the next multiple of the period), so the ticks spanned are not a publish count.
    v = np.asarray(stamps["/joint_commands"])
    spanned = int(round((v.max() - v.min()) / 20_000_000)) + 1
    result["topics"]["/joint_commands"] = {
        "recorded": len(v),
        "published": commands_published,
        "lost": commands_published - len(v),  # at most; see above
        "ticks_spanned_without_a_command": spanned - len(v),
    }
    growth = {}
    for name, samples in rss.items():
        after = [m for t, m in samples if t >= WARM_UP_S]
        growth[name] = (after[-1] / after[0] - 1.0) if len(after) >= 2 else float("nan")
    result["rss_growth_after_warm_up"] = growth
    result["policy_period_p99_ms"] = {
        "median": float(np.median(periods_p99)) if periods_p99 else None,
        "max": float(np.max(periods_p99)) if periods_p99 else None,
    }
    (out / "soak.json").write_text(json.dumps(result, indent=2))
    print(f"[soak] {cycles[0]} motion cycles in {args.minutes:.1f} min, {len(faults)} faults")
    for reason in fault_reasons:
        print(f"  FAULT: {reason}")
    for topic, c in result["topics"].items():
        print(f"  {topic:16s} recorded {c['recorded']:7d} of {c['published']:7d} published, lost {c['lost']}")
    c = result["topics"]["/joint_commands"]
    print(
        f"  /joint_commands: 'lost' includes those published before the recorder matched; "
        f"{c['ticks_spanned_without_a_command']} ticks of the recorded span had no command (timer skips or losses)"
    )
    for name, g in growth.items():
        print(f"  {name:14s} RSS {rss[name][0][1]:.0f} -> {rss[name][-1][1]:.0f} MB, after warm-up {100 * g:+.2f} %")
    p = result["policy_period_p99_ms"]
    print(f"  policy period p99 per motion: median {p['median']} ms, worst {p['max']} ms")
    for topic, c in result["topics"].items():
        print(f"RESULT soak_lost{topic.replace('/', '_')}={c['lost']}")
    print(f"RESULT soak_ticks_without_command={result['topics']['/joint_commands']['ticks_spanned_without_a_command']}")
    for name, g in growth.items():
        print(f"RESULT soak_rss_growth_pct_{name}={100 * g:.2f}")
    print(f"RESULT soak_policy_period_p99_ms_worst={p['max']}")
    print(f"RESULT soak_cycles={cycles[0]}")
    print(f"RESULT soak_faults={len(faults)}")
    bag.unlink(missing_ok=True)


if __name__ == "__main__":
    sys.exit(main())
