"""Transfer campaign: many trials of a student through the real nodes, each under a reality gap
drawn from ranges, judged by the student's own success test.

    ros2 run efgcl_tools campaign --task backflip --trials 50 --gaps config/campaign/default.yaml \
        --seed 0 --out results/campaign/backflip [--record] [--paced] [--min-success 0.9] \
        [--driver mujoco|bullet] [--pd-rate 1000]

`--gap-set NAME=VALUE` (repeatable) puts one term over the file's, for sweeps of a single term:
`--gap-set rotor_inertia_scale=0.0`, `--gap-set "motor_no_load_speed=[30, 60]"` (VALUE is YAML, checked as
a gap file's entry). `--driver` picks sim.launch.xml's simulated driver (MuJoCo, the students' own physics, or PyBullet from
the URDF) and `--pd-rate` its motor drivers' PD loop rate; the policy node refuses a rate slower than the
student states, unless `--measure-pd-rate` (the campaigns `driver_requirements` reads to state a lower one). A gap
term the driver does not model (its read-only parameter supported_gaps) is not drawn for it, and the report names it.

The sim bridge and the policy node run once, as separate processes (lockstep by
default, `--paced` for the wall clock); between trials the campaign sets the
bridge's gap parameters, resets the policy node (/policy/reset) and then the
bridge (/sim/reset), which rebuilds the model with the new gap; in lockstep the
bridge is held at its first tick between trials. Each trial is recorded
(contract topics plus /sim/ground_truth and /sim/com, so anyone can re-judge it)
by one recorder for the whole campaign, its `output` set to the trial's file
(logs/recorder.log), and judged from the recording as the demo judges it;
`--record` keeps every recording (a failed trial's is always kept). FILE is YAML keyed by bridge parameter names:

    driver: {mass_scale: [0.9, 1.1], command_latency: [0.0, 0.02], gyro_bias: [[-0.02, 0.02], [-0.02, 0.02], 0.0]}

a [low, high] pair is drawn uniformly, a scalar is fixed, a list gives one entry per component.
`--jobs N` runs N graphs at once, each on its own ROS domain, with the serial campaign's gaps and seeds trial by
trial; `--runner ray` makes each job a Ray task (a local instance, or a cluster with `--address`; campaign_jobs).
Writes DIR/summary.json (trials, successes, success_rate, ci95 (Wilson), records),
DIR/report.md and PNGs; exits 1 when the success rate is below --min-success.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path
from typing import Dict, List, Tuple

import numpy as np

from efgcl_interface import topics
from efgcl_interface.command import (
    DEFAULT_DRIVER_NODE,
    PHYSICS_RATE_HZ,
    RECORDER_NODE_PARAMETER,
    SENSOR_RATE_HZ,
    SUPPORTED_GAPS_PARAMETER,
    WAIT_FOR_RECORDER_PARAMETER,
)
from efgcl_interface.gaps import beyond_training, load_gap_file
from efgcl_interface.node_params import ESTIMATOR_NODE
from efgcl_interface.outputs import check_output_dir
from efgcl_policy_node.controller import State
from kleiyn_description import robot

from . import processes
from .campaign_jobs import ProcessJobs, RayJobs
from .graph import (
    DRIVERS,
    MOTIONS,
    GraphWatcher,
    check_pd_rate,
    launch_arguments,
    ros2_run,
    ros_env,
    share_dir,
    start_graph,
    stop,
    student_path,
    supported_gaps,
)

RECORDING_RETRIES = 2  # a trial whose recording is incomplete runs again, at most this many times
TRIAL_RECORDER = "mcap_recorder_trials"  # the campaign's recorder node
BETWEEN_TRIALS = "between_trials.mcap"  # what the recorder writes between two trials (in logs/; removed at the end)


def wilson_interval(successes: int, n: int, z: float = 1.96):
    """95 % Wilson score interval of a success rate."""
    if n == 0:
        return (0.0, 1.0)
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (max(0.0, centre - half), min(1.0, centre + half))


def load_gaps(path: str) -> Dict:
    """A gap file's ``driver:`` ranges, every entry checked against the contract's vocabulary
    (efgcl_interface.gaps.load_gap_file) before any process starts."""
    return load_gap_file(path)[0]


def gap_overrides(items: List[str]) -> Dict:
    """``--gap-set NAME=VALUE`` items: each a term of the vocabulary and a value or range it allows."""
    import yaml

    from efgcl_interface.gaps import GapError, check_gap_spec

    out = {}
    for item in items:
        name, sep, text = item.partition("=")
        if not sep:
            raise GapError(f"--gap-set {item!r}: needs NAME=VALUE")
        try:
            value = yaml.safe_load(text)
        except yaml.YAMLError:
            raise GapError(f"--gap-set {item!r}: the value is not YAML") from None
        try:
            check_gap_spec(name.strip(), value)
        except GapError as exc:
            raise GapError(f"--gap-set: {exc}") from None
        out[name.strip()] = value
    return out


def _draw_one(spec, rng):
    if isinstance(spec, list):  # [low, high], checked by load_gaps
        return float(rng.uniform(float(spec[0]), float(spec[1])))
    return float(spec)


def draw_gap(ranges: Dict, rng) -> Dict:
    """One trial's bridge parameters from the ranges (vectors: one spec per component)."""
    from efgcl_interface.gaps import GAPS

    return {
        name: [_draw_one(s, rng) for s in ranges[name]] if GAPS[name].size else _draw_one(ranges[name], rng)
        for name in sorted(ranges)
    }


def check_arguments(args, iface) -> float:
    """Every flag against what it must be, with the student's own facts; the trial command. One line each."""
    from efgcl_interface.gaps import check_seed

    if args.trials < 1:
        raise ValueError(f"--trials {args.trials}: needs at least 1 trial")
    if iface.task != args.task:
        raise ValueError(f"--policy {args.policy}: a {iface.task} student, not a {args.task} one (--task {args.task})")
    command = args.command if args.command is not None else sum(iface.command_range) / 2
    lo, hi = iface.command_range
    if not (math.isfinite(command) and lo <= command <= hi):
        raise ValueError(f"--command {command:g}: outside the student's trained range [{lo:g}, {hi:g}]")
    check_seed(args.seed, "--seed")
    check_seed(args.seed * 1000 + args.trials - 1, f"--seed {args.seed}: the trials' seeds (seed x 1000 + trial)")
    if not (math.isfinite(args.min_success) and 0.0 <= args.min_success <= 1.0):
        raise ValueError(f"--min-success {args.min_success}: a success rate in [0, 1]")
    if not (math.isfinite(args.trial_timeout) and args.trial_timeout > 0):
        raise ValueError(f"--trial-timeout {args.trial_timeout}: a positive number of seconds")
    if not 0 <= args.domain <= 232:
        raise ValueError(f"--domain {args.domain}: a ROS domain id in [0, 232]")
    if args.jobs < 1:
        raise ValueError(f"--jobs {args.jobs}: at least 1 graph")
    if args.address and args.runner != "ray":
        raise ValueError("--address names a Ray cluster: it needs --runner ray")
    if args.domain + args.jobs - 1 > 232:
        raise ValueError(f"--jobs {args.jobs}: domains {args.domain}..{args.domain + args.jobs - 1} pass 232")
    if args.trial_indices is not None:
        bad = [i for i in trial_indices(args) if not 0 <= i < args.trials]
        if bad:
            raise ValueError(f"--trial-indices: {bad} not among the {args.trials} trials")
    check_pd_rate(args.pd_rate)
    return command


class Campaign:
    """The campaign's side of the graph: the bridge's and policy node's services, its view of the graph, and
    one trial at a time (its recorder, the two resets, the wait for the motion, the judgement)."""

    def __init__(self, domain: int, env: Dict, logs: Path, lockstep: bool, estimator: bool = False):
        from rcl_interfaces.srv import SetParameters
        from std_srvs.srv import Trigger

        self.watcher = GraphWatcher(domain)
        self.estimator = estimator  # the state estimator node in the graph: its estimate waited for
        node = self.watcher.node
        self.set_params = node.create_client(SetParameters, f"/{DEFAULT_DRIVER_NODE}/set_parameters")
        self.set_estimator_params = node.create_client(SetParameters, f"/{ESTIMATOR_NODE.node}/set_parameters")
        self.sim_reset = node.create_client(Trigger, "/" + topics.SIM_RESET)
        self.policy_reset = node.create_client(Trigger, "/" + topics.POLICY_RESET)
        self.env, self.logs, self.lockstep = env, logs, lockstep
        self.recorder = self.set_output = None  # the trials' recorder: started with the first trial

    def call(self, client, request, timeout=30.0):
        if not self.watcher.spin_until(client.service_is_ready, timeout):
            raise RuntimeError(f"service {client.srv_name} is not available")
        future = client.call_async(request)
        if not self.watcher.spin_until(future.done, timeout):
            raise RuntimeError(f"service {client.srv_name} did not answer")
        return future.result()

    def supported_gaps(self) -> List[str]:
        """The gap terms the driver models, as it declares them (efgcl_driver_shell: supported_gaps)."""
        from rcl_interfaces.srv import GetParameters

        client = self.watcher.node.create_client(GetParameters, f"/{DEFAULT_DRIVER_NODE}/get_parameters")
        reply = self.call(client, GetParameters.Request(names=[SUPPORTED_GAPS_PARAMETER]))
        if not reply.values or not reply.values[0].string_array_value:
            raise RuntimeError("the driver does not declare supported_gaps")
        return list(reply.values[0].string_array_value)

    def set_bridge_parameters(self, values: Dict, what: str = "the gap") -> None:
        self.set_parameters(self.set_params, values, f"the driver refused {what}")

    def set_parameters(self, client, values: Dict, refused: str) -> None:
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter

        req = SetParameters.Request(
            parameters=[Parameter(name, value=value).to_parameter_msg() for name, value in values.items()]
        )
        for r in self.call(client, req).results:
            if not r.successful:
                raise RuntimeError(f"{refused}: {r.reason}")

    def record_to(self, bag: Path) -> None:
        """The campaign's recorder writes ``bag`` from now on, subscribed to every topic the judgement reads.
        One recorder for all trials: `output` set while it records finishes the file before and goes on in this
        one (efgcl_recording mcap_recorder). A recorder started for each trial took 0.8-3.6 s to start and be
        discovered (DDS found its participant 0.1-2.3 s after it came up), most of a trial's wall time."""
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter

        if self.recorder is None:
            self.recorder = ros2_run(
                "efgcl_recording",
                "mcap_recorder",
                # the campaign's own files: a retried trial replaces its failed attempt
                ["--ros-args", "-r", f"__node:={TRIAL_RECORDER}", "-p", f"output:={bag}", "-p", "overwrite:=true"],
                self.env,
                open(self.logs / "recorder.log", "w"),
            )
            self.set_output = self.watcher.node.create_client(SetParameters, f"/{TRIAL_RECORDER}/set_parameters")
            if not self.watcher.spin_until(lambda: topics.reads_all(self.watcher.node, TRIAL_RECORDER), 30.0):
                raise RuntimeError("the trials' recorder did not subscribe to every topic")
            if self.estimator:  # its estimates held until its own writers have matched the recorder (the first trial)
                self.set_parameters(
                    self.set_estimator_params,
                    {WAIT_FOR_RECORDER_PARAMETER: True, RECORDER_NODE_PARAMETER: TRIAL_RECORDER},
                    "the state estimator refused the recorder",
                )
            return
        request = SetParameters.Request(parameters=[Parameter("output", value=str(bag)).to_parameter_msg()])
        result = self.call(self.set_output, request).results[0]
        if not result.successful:
            raise RuntimeError(f"the trials' recorder refused {bag}: {result.reason}")

    def wait_past_first_ticks(self) -> None:
        """The graph runs: the driver's clock is two ticks on. A reset while it still stood at its first tick
        restarts a clock at 0 s into one at 0 s, and an answer to the old tick carries the new tick's stamp
        (the suspect when a trial's serial and --jobs runs differed by 0.13 mm of apex in CI)."""
        if not self.watcher.wait_clock_past(round(2 * robot.CONTROL_DT * 1e9), 60.0):
            raise RuntimeError("the driver's clock did not advance past its first ticks within 60 s")

    def reset_both(self) -> None:
        """Reset the policy node, then the driver. The policy first: it then takes the driver's restarted clock
        as a fresh start. Its states count from its PASSIVE on: nothing of the previous trial's aftermath may
        end the next one."""
        from std_srvs.srv import Trigger

        states = self.watcher.states
        self.call(self.policy_reset, Trigger.Request())
        if not self.watcher.spin_until(lambda: states and states[-1] == State.PASSIVE, 30.0):
            raise RuntimeError("the policy node did not report PASSIVE after /policy/reset")
        states.clear()
        self.call(self.sim_reset, Trigger.Request())

    def hold(self) -> None:
        """Lockstep, between trials: both reset and the driver held at its first tick (no recorder named, so it
        waits for one). Otherwise it simulated the aftermath at full speed while the campaign stopped a recorder,
        judged the trial and started the next recorder: most of a serial campaign's CPU, and the reason two
        jobs at once were no faster on two cores (results/benchmarks.md)."""
        if not self.lockstep:
            return
        self.wait_past_first_ticks()
        self.set_bridge_parameters({RECORDER_NODE_PARAMETER: "", WAIT_FOR_RECORDER_PARAMETER: True}, "the hold")
        self.reset_both()

    def start_motion(self, trial: int) -> int:
        """Reset the policy node, then the bridge, and (lockstep) release the held driver to the trials' recorder;
        returns how often the reset had to be repeated."""
        states = self.watcher.states
        if not self.lockstep:
            self.wait_past_first_ticks()
        restarts = 0
        while True:
            # lockstep: held since hold(), the driver sent no first tick that an old answer could carry
            self.reset_both()
            if self.lockstep:  # its first tick goes once the recorder is matched by the driver's writers
                self.set_bridge_parameters({RECORDER_NODE_PARAMETER: TRIAL_RECORDER}, "the recorder")
            # seen about once in 60 trials before the bridge waited for the recorder's matching (0 in 150
            # since): the restarted first tick never started the policy. The trial is started again, and counted.
            if self.watcher.spin_until(lambda: bool(states), 10.0) or restarts >= 2:
                return restarts
            restarts += 1
            print(f"[campaign] trial {trial + 1}: no policy state 10 s after the reset; resetting again", flush=True)

    def wait_for_motion(self, timeout: float, procs) -> List[str]:
        """The policy node's states until the motion ended (HOLD after RUNNING) or faulted, then half a second
        of the aftermath on the sim clock."""
        states = self.watcher.states
        self.watcher.spin_until(
            lambda: State.RUNNING in states
            and states[-1] in (State.HOLD, State.FAULT)
            or (states and states[-1] == State.FAULT),
            timeout,
            list(procs.values()),
        )
        seen = list(states)
        self.watcher.wait_sim_time(0.5, 30.0)
        if self.estimator and not self.watcher.wait_for_estimate(60.0, list(procs.values())):
            print("[campaign] the state estimator did not catch up with the driver within 60 s", flush=True)
        return seen

    def run_trial(self, trial: int, gap: Dict, bag: Path, judge, keep_bag: bool, procs) -> Tuple[Dict, str]:
        """One trial under ``gap``: (its record, its line). A recording that lost what the judgement reads is
        run again (the physics is deterministic), at most RECORDING_RETRIES times."""
        self.set_bridge_parameters(gap)
        for attempt in range(1 + RECORDING_RETRIES):
            self.record_to(bag)
            restarts = self.start_motion(trial)
            states = self.wait_for_motion(judge.trial_timeout, procs)
            self.record_to(self.logs / BETWEEN_TRIALS)  # the trial's file complete, to be judged
            self.hold()  # the driver waits while the recording is judged
            record = {"trial": trial, "gap": gap, "states": list(dict.fromkeys(states)), "restarts": restarts}
            line = judge(record, states, bag)
            disagree = record.get("estimate_success", record["success"]) != record["success"]
            if keep_bag or not record["success"] or disagree:  # kept to re-judge: a failure, or two verdicts
                record["bag"] = str(bag)
            else:
                bag.unlink(missing_ok=True)
            if not record.get("recording_failed") or attempt == RECORDING_RETRIES:
                break
            print(
                f"[campaign] trial {trial + 1}: {record['metrics'].get('judgement_error') or record['metrics'].get('error')}; "
                "running it again",
                flush=True,
            )
        record["attempts"] = attempt + 1
        return record, line


class Judge:
    """A trial's verdict from its recording, by the student's own success test (as the demo judges)."""

    def __init__(self, iface, command: float, trial_timeout: float):
        self.iface, self.test, self.command, self.trial_timeout = iface, iface.success_test(), command, trial_timeout

    def __call__(self, record: Dict, states: List[str], bag: Path) -> str:
        """Fills record's metrics, success and recording_failed; returns the trial's line."""
        from .analysis import RecordingError, describe_metrics, judge_run, load_run

        try:
            if not states or states[-1] != State.HOLD:
                raise RecordingError(f"the motion did not complete (states {record['states']})")
            run = load_run(str(bag), after_restart=True)
            m = judge_run(run, self.test, self.command, self.iface.episode_length_s)
            record.update(metrics=m, success=bool(m["success"]), recording_failed="judgement_error" in m)
            if "estimate" in m:  # the onboard verdict beside the ground truth's, and how far its figures are
                record["estimate_success"] = bool(m["estimate"]["success"])
                record["verdicts_agree"] = bool(m.get("verdicts_agree", True))
                record["estimate_errors"] = {
                    k: m["estimate"][k] - m[k]
                    for k in ("apex_m", "rotation_rad", "landing_height_error_m", "tilt_at_end_rad")
                    if k in m and k in m["estimate"]
                }
            line = describe_metrics(m)
            if "estimate" in m and not m.get("verdicts_agree", True):
                line += f" | onboard estimate DISAGREES: {describe_metrics(m['estimate'])}"
            return line
        except RecordingError as exc:
            record.update(metrics={"error": str(exc)}, success=False)
            # lost ground truth, or a file that cannot be read: a recording failure, not the robot's
            record["recording_failed"] = "motion did not complete" not in str(exc)
            return f"FAILURE: {exc}"


RESULT_FILES = ("summary.json", "report.md")


def write_results(summary: Dict, out: Path, figures: bool = True) -> None:
    """summary.json (replaced whole: a kill mid-write leaves the previous one) and the report; its figures
    only when asked (at the end: drawn after every trial they took 1.5-2 s of the campaign's CPU a trial)."""
    tmp = out / ".summary.json.tmp"
    tmp.write_text(json.dumps(summary, indent=2))
    os.replace(tmp, out / "summary.json")
    report(summary, out, figures)


def prepare_output(out_arg: str, force: bool) -> Tuple[Path, Path]:
    """DIR (refused if it holds earlier results, unless --force) with bags/ (emptied) and logs/."""
    out = check_output_dir(out_arg, force)
    (out / "bags").mkdir(parents=True, exist_ok=True)
    # --force: an earlier campaign's trials and figures must not pass for this one's (a stale plot stayed
    # linked from the new report)
    for old in [*(out / "bags").glob("trial_*.mcap"), *(out / name for name in RESULT_FILES), *out.glob("*.png")]:
        if old.is_file():
            old.unlink()
    logs = out / "logs"
    logs.mkdir(exist_ok=True)
    return out, logs


def sensors_between_ticks(args) -> bool:
    """Whether a lockstep graph sends its sensors between ticks (at the sensor rate): asked for, or the estimator
    node in the lock needs them."""
    return bool(args.estimator or args.sensors_between_ticks)


def summarize(
    args, policy: Path, iface, command: float, ranges: Dict, lockstep: bool, records, wall_s: float, not_modelled
) -> Dict:
    n, k = len(records), sum(r["success"] for r in records)
    return {
        # a campaign stopped early (a signal, a node that died) keeps what it measured, marked so
        "complete": n == len(trial_indices(args)),
        "trials_planned": args.trials,
        "task": args.task,
        "driver": args.driver,
        "pd_rate_hz": args.pd_rate,
        # the student ran on a PD loop slower than it states, to measure it (the policy node warned, not refused)
        "measure_pd_rate": bool(args.measure_pd_rate),
        # gap terms of the file the driver's engine does not model: not drawn for it
        "terms_not_modelled": list(not_modelled),
        "policy": str(policy),
        "command": command,
        "gaps": args.gaps,
        "gap_set": list(args.gap_set),
        "gap_ranges": ranges,
        # what the student never trained under: judged all the same, and named
        "beyond_training": beyond_training(ranges, iface.conventions.get("nominal_evaluation") or {}, iface.control_dt),
        "seed": args.seed,
        "mode": "lockstep" if lockstep else "paced",
        "trials": n,
        "successes": k,
        "success_rate": k / n if n else 0.0,
        "ci95": list(wilson_interval(k, n)),
        "success_test": iface.success_test().describe(),
        # the onboard estimate's verdict (what the robot could say) against the ground truth's, trial by trial;
        # the rate of the sensors it was estimated from (a lockstep graph sends them at its ticks alone unless told)
        "estimate_sensor_rate_hz": SENSOR_RATE_HZ
        if not lockstep or sensors_between_ticks(args)
        else 1.0 / iface.control_dt,
        "estimate_successes": sum(r.get("estimate_success", False) for r in records),
        "verdicts_disagree": sum(not r.get("verdicts_agree", True) for r in records if "verdicts_agree" in r),
        "verdicts_compared": sum("verdicts_agree" in r for r in records),
        "wall_s": round(wall_s, 1),
        "records": records,
    }


def run(args) -> int:
    from efgcl_interface.artifact import load_artifact

    share = share_dir()
    policy = Path(args.policy) if args.policy else student_path(share, args.task)
    iface = load_artifact(str(policy)).interface
    command = check_arguments(args, iface)
    overrides = gap_overrides(args.gap_set)
    # a term set by name on an engine that lacks it is refused (a file's such terms are not drawn, and named)
    lacking = sorted(set(overrides) - supported_gaps(args.driver))
    if lacking:
        raise ValueError(
            f"--gap-set {', '.join(lacking)}: the {args.driver} driver does not model "
            f"{' or '.join(lacking)} (it models {', '.join(sorted(supported_gaps(args.driver)))})"
        )
    ranges = dict(load_gaps(args.gaps), **overrides)
    # every trial's gap is drawn in one sequence, whichever trials this process runs (--jobs: the same gaps and
    # seeds trial by trial as a serial campaign)
    rng = np.random.default_rng(args.seed)
    gaps = [draw_gap(ranges, rng) for _ in range(args.trials)]
    out, logs = prepare_output(args.out, args.force)
    if args.jobs > 1 or args.runner == "ray":
        return run_jobs(args, policy, iface, command, ranges, out, logs)
    env = ros_env(args.domain)
    lockstep = not args.paced
    judge = Judge(iface, command, args.trial_timeout)
    # the graph of sim.launch.xml without its recorder (the campaign's own records the trials)
    arguments = launch_arguments(
        args.task,
        policy,
        command,
        lockstep,
        record=False,
        driver=args.driver,
        pd_rate=args.pd_rate,
        estimator=args.estimator,
        sensors_between_ticks=sensors_between_ticks(args),
        allow_slower_pd_loop=args.measure_pd_rate,
    )
    procs: Dict = {}
    records: List[Dict] = []
    not_modelled: List[str] = []
    t_start = time.monotonic()
    camp = None

    def results() -> Dict:
        return summarize(
            args, policy, iface, command, ranges, lockstep, records, time.monotonic() - t_start, not_modelled
        )

    try:
        procs = start_graph(share / "launch" / "sim.launch.xml", arguments, env, logs)
        camp = Campaign(args.domain, env, logs, lockstep, args.estimator)
        supported = camp.supported_gaps()
        not_modelled = sorted(set(ranges) - set(supported))
        if not_modelled:
            print(f"[campaign] the {args.driver} driver does not model {not_modelled}: not drawn", flush=True)
        camp.hold()
        for i in trial_indices(args):
            gap = {k: v for k, v in gaps[i].items() if k in supported}
            gap = dict(gap, seed=args.seed * 1000 + i)  # the sensor noise of each trial differs, reproducibly
            bag = out / "bags" / f"trial_{i:03d}.mcap"
            record, line = camp.run_trial(i, gap, bag, judge, args.record, procs)
            records.append(record)
            write_results(results(), out, figures=False)  # after every trial: a stop loses at most the trial under way
            done = sum(r["success"] for r in records)
            print(
                f"[campaign] trial {i + 1}/{args.trials} ({time.monotonic() - t_start:.0f} s): {line} "
                f"| {done}/{len(records)} so far",
                flush=True,
            )
            if any(processes.poll(p) is not None for p in [*procs.values(), camp.recorder]):
                raise RuntimeError(f"a node exited; see {logs}")
    finally:
        if camp is not None:
            camp.watcher.close()
        stop(procs)
        processes.stop_all()  # the trials' recorder too, whatever ended the loop
        (logs / BETWEEN_TRIALS).unlink(missing_ok=True)
        summary = results()
        # on every path out, the trials done (complete: false if stopped early); a job of --jobs draws no
        # figures (the campaign that merges the jobs draws them)
        write_results(summary, out, figures=args.trial_indices is None)
        if not summary["complete"]:
            print(
                f"[campaign] stopped after {summary['trials']} of {args.trials} trials; "
                f"{out / 'summary.json'} holds them (complete: false)",
                flush=True,
            )
    print(
        f"[campaign] {args.task}: {summary['successes']}/{summary['trials']} = {summary['success_rate']:.1%} "
        f"(95 % CI {summary['ci95'][0]:.1%}-{summary['ci95'][1]:.1%}); {out / 'summary.json'}"
    )
    return 0 if summary["success_rate"] >= args.min_success else 1


def trial_indices(args) -> List[int]:
    """The trials this process runs: all, or a job's share of a --jobs campaign (--trial-indices)."""
    if args.trial_indices is None:
        return list(range(args.trials))
    return [int(i) for i in args.trial_indices.split(",") if i]


def run_jobs(args, policy: Path, iface, command: float, ranges: Dict, out: Path, logs: Path) -> int:
    """--jobs N: N campaigns at once, each its own graph on its own ROS domain (--domain + job), trial i in job
    i mod N with the gap and seed of the serial campaign's trial i; child processes here, or Ray tasks (--runner
    ray, campaign_jobs). Their records are merged in trial order into DIR/summary.json as they come (a stop keeps
    what was measured); every job is stopped on every path out."""
    jobs = [list(range(k, args.trials, args.jobs)) for k in range(args.jobs)]
    jobs = [j for j in jobs if j]
    # each job is this campaign's flags, its own output, domain and trials
    passed = ["--task", args.task, "--trials", str(args.trials), "--gaps", args.gaps, "--seed", str(args.seed)]
    passed += [f"--gap-set={item}" for item in args.gap_set]
    passed += ["--policy", str(policy), "--command", repr(command), "--driver", args.driver]
    passed += ["--pd-rate", repr(args.pd_rate), "--trial-timeout", repr(args.trial_timeout)]
    flags = {"--record": args.record, "--paced": args.paced, "--estimator": args.estimator}
    flags["--measure-pd-rate"] = args.measure_pd_rate
    flags["--sensors-between-ticks"] = args.sensors_between_ticks
    passed += [flag for flag, on in flags.items() if on]
    t_start = time.monotonic()
    job_dirs = [out / "jobs" / f"job_{k}" for k in range(len(jobs))]
    seen = set()

    def merged() -> List[Dict]:
        records = []
        for d in job_dirs:
            try:
                records += json.loads((d / "summary.json").read_text())["records"]
            except (OSError, ValueError, KeyError):
                continue  # not written yet, or being replaced: the next look takes it
        return sorted(records, key=lambda r: r["trial"])

    def results(records) -> Dict:
        summary = summarize(
            args, policy, iface, command, ranges, not args.paced, records, time.monotonic() - t_start, []
        )
        summary["jobs"], summary["runner"] = len(jobs), args.runner
        summary["terms_not_modelled"] = sorted(set(ranges) - supported_gaps(args.driver))
        return summary

    records: List[Dict] = []
    runner = None
    try:
        runner = RayJobs(len(jobs), args.address) if args.runner == "ray" else ProcessJobs()
        for k, trials in enumerate(jobs):
            cmd = [sys.executable, "-m", "efgcl_tools.campaign", *passed, "--out", str(job_dirs[k]), "--force"]
            cmd += ["--domain", str(args.domain + k), "--trial-indices", ",".join(map(str, trials))]
            runner.start(cmd, ros_env(args.domain + k), str(logs / f"job_{k}.log"))
            print(
                f"[campaign] job {k}: trials {[t + 1 for t in trials]} on ROS domain {args.domain + k} ({runner.name})",
                flush=True,
            )
        while True:
            codes = runner.codes()
            records = merged()
            new = [r for r in records if r["trial"] not in seen]
            for r in new:
                if r["trial"] not in seen:
                    seen.add(r["trial"])
                    verdict = "SUCCESS" if r["success"] else "FAILURE"
                    print(
                        f"[campaign] trial {r['trial'] + 1}/{args.trials} ({time.monotonic() - t_start:.0f} s): "
                        f"{verdict} | {sum(x['success'] for x in records)}/{len(records)} so far",
                        flush=True,
                    )
            if new:  # summary and report again for new trials (the figures once, at the end)
                write_results(results(records), out, figures=False)
            if all(c is not None for c in codes):
                break
            failed = [k for k, c in enumerate(codes) if c not in (None, 0, 1)]
            if failed:
                raise RuntimeError(f"job {failed[0]} exited {codes[failed[0]]}; see {logs}/job_{failed[0]}.log")
            time.sleep(1.0)
    finally:
        if runner is not None:
            runner.stop()
        records = merged()
        for r in records:  # the kept recordings beside the merged summary, as a serial campaign keeps them
            if "bag" in r and Path(r["bag"]).exists():
                target = out / "bags" / Path(r["bag"]).name
                os.replace(r["bag"], target)
                r["bag"] = str(target)
        summary = results(records)
        write_results(summary, out)
    print(
        f"[campaign] {args.task}: {summary['successes']}/{summary['trials']} = {summary['success_rate']:.1%} "
        f"(95 % CI {summary['ci95'][0]:.1%}-{summary['ci95'][1]:.1%}); {out / 'summary.json'}"
    )
    return 0 if summary["success_rate"] >= args.min_success else 1


def report(summary: Dict, out: Path, figures: bool = True) -> None:
    """report.md, and with ``figures`` the success-against-gap and metric-distribution plots it shows."""
    recs = summary["records"]
    ok = np.array([r["success"] for r in recs], dtype=bool)
    rate = summary.get("estimate_sensor_rate_hz", SENSOR_RATE_HZ)  # an older summary: the rate was not said
    varying = [k for k, v in summary["gap_ranges"].items() if not isinstance(v, (int, float))]
    columns = []
    for name in varying:
        values = np.array([r["gap"][name] for r in recs], dtype=float)
        columns += [
            (name if values.ndim == 1 else f"{name}[{j}]", values if values.ndim == 1 else values[:, j])
            for j in range(1 if values.ndim == 1 else values.shape[1])
        ]
    key = "apex_m" if any("apex_m" in r["metrics"] for r in recs) else "rotation_rad"
    values = [r["metrics"][key] for r in recs if key in r["metrics"]]
    if figures:
        draw_figures(summary, out, ok, columns, key, values)
    lo, hi = summary["ci95"]
    lines = [
        f"# Transfer campaign: {summary['task']}",
        "",
        *(
            []
            if summary.get("complete", True)
            else [f"**Incomplete: stopped after {summary['trials']} of {summary['trials_planned']} trials.**", ""]
        ),
        f"**{summary['successes']}/{summary['trials']} = {summary['success_rate']:.1%}** "
        f"(95 % Wilson interval {lo:.1%}-{hi:.1%}), {summary['mode']}, gaps from `{summary['gaps']}`"
        + "".join(f" `--gap-set {item}`" for item in summary["gap_set"])
        + ", "
        f"seed {summary['seed']}, {summary['wall_s']} s.",
        "",
        f"Driver: {summary['driver']}, PD loop {summary['pd_rate_hz']:g} Hz"
        + (" (measured: slower than the student states)" if summary.get("measure_pd_rate") else "")
        + ". Gap terms of the file it does not "
        "model (not drawn): " + (", ".join(f"`{t}`" for t in summary["terms_not_modelled"]) or "none"),
        "",
        f"Success test (from the student): {summary['success_test']}",
        "",
        f"Onboard estimate (encoders + IMU only, {rate:g} Hz sensors): {summary.get('estimate_successes', 0)}/"
        f"{summary['trials']} successes; the verdicts of estimate and ground truth disagree in "
        f"{summary.get('verdicts_disagree', 0)} of {summary.get('verdicts_compared', 0)} trials judged by both."
        + (
            f" The sensors came at the control rate only, not the robot's {SENSOR_RATE_HZ:g} Hz: a flip's rotation"
            " integrated from them is up to 0.1 rad off (results/estimator.md); `--sensors-between-ticks` sends"
            " them at the sensor rate."
            if rate < SENSOR_RATE_HZ
            else ""
        ),
        "",
        "Beyond the student's training randomisation: "
        + (", ".join(f"`{k}` ({v})" for k, v in summary["beyond_training"].items()) or "nothing"),
        "",
        "| trial | success | " + key + " | landing error (m) | tilt (rad) | gap |",
        "|---|---|---|---|---|---|",
    ]
    for r in recs:
        m = r["metrics"]
        gap = ", ".join(
            f"{k}={v:.3g}" if isinstance(v, float) else f"{k}={[round(x, 3) for x in v]}"
            for k, v in r["gap"].items()
            if k != "seed"
        )
        if "error" in m:
            lines.append(f"| {r['trial']} | no | - | - | - | {gap} ({m['error']}) |")
        else:
            lines.append(
                f"| {r['trial']} | {'yes' if r['success'] else 'no'} | {m[key]:.3f} | "
                f"{m['landing_height_error_m']:+.3f} | {m['tilt_at_end_rad']:.2f} | {gap} |"
            )
    lines.append("")
    if figures and columns:
        lines += ["![success against each gap parameter](success_vs_gap.png)", ""]
    if figures and values:
        lines += [f"![distribution]({key}_distribution.png)", ""]
    (out / "report.md").write_text("\n".join(lines))


def draw_figures(summary: Dict, out: Path, ok, columns, key: str, values) -> None:
    """success_vs_gap.png (each varying gap term against the verdicts) and KEY_distribution.png."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    recs = summary["records"]
    if columns:
        cols = 3
        rows = math.ceil(len(columns) / cols)
        fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, 2.6 * rows), squeeze=False)
        jitter = np.random.default_rng(0).uniform(-0.08, 0.08, len(recs))
        for ax, (name, column) in zip(axes.flat, columns):
            ax.scatter(column, ok.astype(float) + jitter, c=np.where(ok, "C2", "C3"), s=12)
            ax.set_yticks([0, 1], ["fail", "success"])
            ax.set_title(name, fontsize=9)
        for ax in list(axes.flat)[len(columns) :]:
            ax.axis("off")
        fig.tight_layout()
        fig.savefig(out / "success_vs_gap.png", dpi=70)
        plt.close(fig)
    if values:
        fig, ax = plt.subplots(figsize=(6, 3))
        ax.hist(values, bins=20)
        ax.axvline(summary["command"], color="k", lw=1, label="target")
        ax.set_xlabel(key)
        ax.legend()
        fig.tight_layout()
        fig.savefig(out / f"{key}_distribution.png", dpi=70)
        plt.close(fig)


# SIGTERM (a timeout, a kill) ends like SIGINT: the graph's processes are stopped, none is orphaned on the domain
@processes.sigterm_ends_with_its_code
def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="campaign", description=__doc__.splitlines()[0])
    parser.add_argument("--task", required=True, choices=MOTIONS)
    parser.add_argument("--trials", type=int, default=50)
    parser.add_argument("--gaps", required=True, help="YAML of bridge gap parameters: value or [low, high]")
    parser.add_argument(
        "--gap-set", action="append", default=[], metavar="NAME=VALUE", help="one gap term over the file's (YAML value)"
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", required=True)
    parser.add_argument("--force", action="store_true", help="replace the results of an earlier campaign in --out")
    parser.add_argument("--policy", default=None)
    parser.add_argument("--command", type=float, default=None)
    parser.add_argument("--record", action="store_true", help="keep each trial's recording (DIR/bags/)")
    parser.add_argument("--paced", action="store_true", help="bridge on the wall clock instead of lockstep")
    parser.add_argument("--driver", default="mujoco", choices=DRIVERS, help="the simulated driver's engine")
    parser.add_argument(
        "--estimator", action="store_true", help="the onboard state estimator node in the graph (its topics recorded)"
    )
    parser.add_argument(
        "--sensors-between-ticks",
        action="store_true",
        help="lockstep: the driver's sensors at every publish period (500 Hz, for the estimate), not only at ticks",
    )
    parser.add_argument("--pd-rate", type=float, default=PHYSICS_RATE_HZ, help="Hz of the driver's PD loop")
    parser.add_argument(
        "--measure-pd-rate",
        action="store_true",
        help="run the student on a --pd-rate slower than its metadata states (the policy node warns instead of "
        "refusing): the campaigns driver_requirements measures a student's PD rate from",
    )
    parser.add_argument("--min-success", type=float, default=0.0)
    parser.add_argument("--trial-timeout", type=float, default=120.0, help="wall s for one trial")
    parser.add_argument("--domain", type=int, default=int(os.environ.get("ROS_DOMAIN_ID", "18")))
    parser.add_argument(
        "--jobs", type=int, default=1, help="graphs at once, each on its own ROS domain (--domain, --domain + 1, ...)"
    )
    parser.add_argument(
        "--runner",
        choices=["processes", "ray"],
        default="processes",
        help="--jobs: who runs the jobs, child processes here or Ray tasks (a local instance, or --address)",
    )
    parser.add_argument("--address", help="--runner ray: an existing Ray cluster (default: a local instance)")
    parser.add_argument("--trial-indices", default=None, help=argparse.SUPPRESS)  # a job's share of --jobs
    args = parser.parse_args(argv)
    try:
        return run(args)
    except (ValueError, RuntimeError, OSError) as exc:
        print(f"campaign: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
