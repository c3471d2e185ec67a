"""Soak run (printed and written to results/, never asserted): the sim bridge at 1 kHz physics / 500 Hz
sensors on the wall clock, the policy node cycling PASSIVE -> STAND_UP -> READY -> RUNNING -> HOLD (a
/policy/reset after each motion) with the Jump student, the state estimator (placing the base in TF, as in
sim.launch.xml with estimator:=true) and the recorder, for --minutes (default 10). A FAULT
(a stall past the stale-sensor limit, a fall) is counted with its reason from the policy node's log, and
followed by /sim/reset and /policy/reset: a fallen robot is stood up again.

    python benchmarks/soak.py [--minutes 10] [--out results/soak]
    python benchmarks/soak.py --minutes 30 --load 2     # under load: real-time settings on, then off

With --load N, N CPU-bound processes (normal priority) run for the whole of each run, and the soak runs twice,
side by side: with the real-time settings on (the policy node at SCHED_FIFO 50 with its memory locked and the
collector outside motions; the bridge, standing in for the robot's driver, under `chrt -f 45`), then with
them off. The RESULT lines with the `soak_` names of issue 24 are those of the run with the settings on;
the run without them ends in the same names with `_off`.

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
import signal
import sys
import time
from pathlib import Path

import numpy as np
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from std_msgs.msg import String
from std_srvs.srv import Trigger

ROOT = Path(os.environ.get("EFGCL_ROOT", Path(__file__).resolve().parents[1]))
from efgcl_testing.ros_harness import Proc, RosTestNode, next_domain  # noqa: E402
from efgcl_tools.graph import BRIDGE_REALTIME_PREFIX, REALTIME_PRIORITY  # noqa: E402

WARM_UP_S = 60.0


def rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


REALTIME = {"thread_priority": REALTIME_PRIORITY, "lock_memory": True, "gc_policy": "outside_motions"}


def main():
    from efgcl_tools import processes

    processes.exit_on_sigterm()  # a timeout's SIGTERM stops the nodes this benchmark started
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=10.0)
    parser.add_argument("--out", default=str(ROOT / "results" / "soak"))
    parser.add_argument(
        "--policy-nice", type=int, default=0, help="run the policy node under `nice -n N` (< 0: before the others)"
    )
    parser.add_argument("--load", type=int, default=0, help="CPU-bound processes beside the graph (then: on and off)")
    parser.add_argument("--only", choices=("on", "off"), help="with --load: one of the two runs")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.load <= 0:
        result = run_soak(args.minutes, args.policy_nice, out / "soak.json")
        print_results(result, "")
        return 0
    if args.only != "on":
        off = run_soak(args.minutes, args.policy_nice, out / "soak_load_rt_off.json", args.load, realtime=False)
        print_results(off, "_off")
    if args.only != "off":
        on = run_soak(args.minutes, args.policy_nice, out / "soak_load_rt_on.json", args.load, realtime=True)
        print_results(on, "")
    return 0


def busy_loads(n: int):
    """n CPU-bound processes at normal priority (the competing work of a busy robot computer)."""
    from efgcl_tools import processes

    return [processes.start([sys.executable, "-c", "while True: pass"]) for _ in range(n)]


def run_soak(minutes: float, policy_nice: int, json_path: Path, load: int = 0, realtime: bool = False) -> dict:
    from efgcl_tools import processes

    bag = Path("/tmp") / f"soak_{os.getpid()}_{'on' if realtime else 'off'}.mcap"
    bag.unlink(missing_ok=True)
    domain = next_domain()
    policy = {"policy": str(ROOT / "policies" / "jump_student.pt"), "auto_start": True, "command": 0.25}
    if realtime:
        policy.update(REALTIME)
    procs = {
        "mcap_recorder": Proc("efgcl_recording", "mcap_recorder", domain, {"output": str(bag)}),
        "sim_bridge": Proc(
            "efgcl_sim_bridge",
            "sim_bridge",
            domain,
            {"publish_base_tf": False},
            prefix=list(BRIDGE_REALTIME_PREFIX) if realtime else None,
        ),
        # on the robot's computer beside the policy: real-time like the driver stand-in where the settings are on
        "state_estimator": Proc(
            "efgcl_estimator", "state_estimator", domain, prefix=list(BRIDGE_REALTIME_PREFIX) if realtime else None
        ),
        "policy_node": Proc(
            "efgcl_policy_node",
            "policy_node",
            domain,
            policy,
            prefix=["nice", "-n", str(policy_nice)] if policy_nice else None,
        ),
    }
    loads = busy_loads(load)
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
    end = t0 + minutes * 60.0
    next_sample = t0
    print(
        f"[soak] {minutes:.1f} min, load {load}, real-time settings {'on' if realtime else 'off'}, recording to {bag}",
        flush=True,
    )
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
    processes.stop(loads, sig=signal.SIGKILL, timeout=5)
    for name in ("policy_node", "state_estimator", "sim_bridge", "mcap_recorder"):
        procs[name].stop(timeout=60)
    tn.close()
    # the policy node says at exit how many commands it published
    policy_log = procs["policy_node"].output()
    said = re.findall(r"policy_node: (\d+) commands published", policy_log)
    commands_published = int(said[-1]) if said else -1
    fault_reasons = re.findall(r"state FAULT: (.*?) \(node time", policy_log)
    # the estimator says each time its input stops for stale_after (0.1 s of wall clock)
    estimator_stale = len(re.findall(r"no joint_states \+ imu/data pair for", procs["state_estimator"].output()))

    stamps = {}
    with open(bag, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, _, msg in reader.iter_decoded_messages(
            topics=["/joint_states", "/imu/data", "/joint_commands", "/odom"]
        ):
            st = msg.header.stamp
            stamps.setdefault(channel.topic, []).append(st.sec * 10**9 + st.nanosec)
    result = {
        "minutes": minutes,
        "load": load,
        "realtime": REALTIME if realtime else None,
        "realtime_lines": re.findall(r"real-time: .*", policy_log),
        "policy_nice": policy_nice,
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
    # recorder memory: mean RSS by thirds of the run (the growth: second third to last third)
    rec = [m for _, m in rss["mcap_recorder"]]
    thirds = [float(np.mean(part)) for part in np.array_split(np.asarray(rec), 3)] if len(rec) >= 3 else []
    result["recorder_rss_thirds_mb"] = thirds
    result["recorder_rss_growth_pct"] = 100 * (thirds[2] / thirds[1] - 1.0) if thirds else float("nan")
    result["stale_faults"] = sum("stale" in r for r in fault_reasons)
    # every sensor pair estimated: the odometry recorded against the joint states recorded (both best effort)
    result["estimator"] = {
        "stale_said": estimator_stale,
        "odom_recorded": len(stamps.get("/odom", [])),
        "joint_states_recorded": len(stamps["/joint_states"]),
        "odom_without_joint_state": len(set(stamps.get("/odom", [])) - set(stamps["/joint_states"])),
    }
    result["falls"] = sum("orientation" in r for r in fault_reasons)
    json_path.write_text(json.dumps(result, indent=2))
    bag.unlink(missing_ok=True)
    return result


def print_results(result: dict, suffix: str) -> None:
    """The run's figures, then its RESULT lines (names ending in ``suffix``)."""
    cycles, faults, fault_reasons = result["cycles"], result["faults"]["at_s"], result["faults"]["reasons"]
    growth, rss = result["rss_growth_after_warm_up"], result["rss_mb"]
    print(f"[soak{suffix}] load {result['load']}, real-time settings: {result['realtime_lines'] or 'off'}")
    print(f"[soak{suffix}] {cycles} motion cycles in {result['minutes']:.1f} min, {len(faults)} faults")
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
    print(f"  recorder RSS by thirds {['%.1f' % m for m in result['recorder_rss_thirds_mb']]} MB")
    x = suffix
    for topic, c in result["topics"].items():
        print(f"RESULT soak_lost{topic.replace('/', '_')}{x}={c['lost']}")
    print(
        f"RESULT soak_ticks_without_command{x}={result['topics']['/joint_commands']['ticks_spanned_without_a_command']}"
    )
    for name, g in growth.items():
        print(f"RESULT soak_rss_growth_pct_{name}{x}={100 * g:.2f}")
    print(f"RESULT soak_policy_period_p99_ms_worst{x}={p['max']}")
    print(f"RESULT soak_cycles{x}={cycles}")
    print(f"RESULT soak_faults{x}={len(faults)}")
    # issue 24's names
    print(f"RESULT soak_period_p99_ms{x}={p['max']}")
    print(f"RESULT soak_stale_faults{x}={result['stale_faults']}")
    print(f"RESULT soak_falls{x}={result['falls']}")
    print(f"RESULT soak_reliable_lost{x}={result['topics']['/joint_commands']['lost']}")
    print(f"RESULT soak_recorder_rss_growth_pct{x}={result['recorder_rss_growth_pct']:.2f}")
    e = result["estimator"]
    print(
        f"  estimator: stale {e['stale_said']} times; odom recorded {e['odom_recorded']} of {e['joint_states_recorded']} joint states"
    )
    print(f"RESULT soak_estimator_stale{x}={e['stale_said']}")
    print(
        f"RESULT soak_estimator_odom_per_joint_state{x}={e['odom_recorded'] / max(1, e['joint_states_recorded']):.4f}"
    )


if __name__ == "__main__":
    sys.exit(main())
