"""Bad input, round two (issue 23): values a node accepted and died on, flags that started a whole graph for
nothing, and processes left behind. Each case through the real executable or parameter service: one line,
exit 2, before anything starts; a bad value set while running is refused with its reason and the node
lives on; a campaign stopped mid-trial leaves no process of its own.
"""

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest
import yaml
from cli import run_cli
from efgcl_testing.ros_harness import Proc, RosTestNode, executable, next_domain, next_domains
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from std_srvs.srv import Trigger
from test_badinput_outputs import one_line_refusal

from efgcl_interface.command import DEFAULT_DRIVER_NODE
from efgcl_interface.gaps import GAPS, GapError, check_gap_spec, check_gap_value

ROOT = Path(__file__).resolve().parents[3]
STUDENT = ROOT / "policies" / "jump_student.pt"
GAPS_FILE = ROOT / "config" / "campaign" / "default.yaml"


def node_start(mode, package, name, *params, timeout=60):
    """A node started with ``-p`` each of ``params`` on a domain of its own, the ``cli_mode`` way: in this process
    through its console-script entry point (the unit tier: a refusal comes before any DDS traffic), or as the real
    executable (the full suite)."""
    args = ["--ros-args"]
    for p in params:
        args += ["-p", p]
    env = {"ROS_DOMAIN_ID": str(next_domain()), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    return run_cli(mode, package, name, *args, env=env, timeout=timeout)


@pytest.mark.parametrize(
    "param, words",
    [
        ("physics_rate:=abc", "is not a number"),
        ("pd_rate_hz:=300.0", "PD rate 300 Hz: its period must be a whole number of physics steps"),
        ("command_timeout:=nan", "command_timeout:=nan"),
        ("lockstep_deadline:=0.0", "[0.01, 60.0]"),
        ("seed:=-5", "seed -5 is not an integer"),
        ("mass_scale:=-1.0", "outside its physical range"),
        ("friction_scale:=.nan", "not finite"),
        ("motor_strength:=.inf", "not finite"),
        ("joint_pos_noise:=-0.1", "joint_pos_noise: -0.1 rad is outside"),
        ("initial_joint_offset:=.nan", "not finite"),
        ("gyro_bias:=[1.0]", "needs 3 numbers"),
        # round three: rates that divided by zero or overflowed
        ("physics_rate:=0.0", "physics_rate:=0.0 is not a number in [1.0, 100000.0]"),
        ("physics_rate:=1e-300", "physics_rate:=1e-300 is not a number in [1.0, 100000.0]"),
        ("publish_rate:=1e-300", "publish_rate:=1e-300 is not a number in [1.0, 100000.0]"),
    ],
)
def test_badinput_bridge_start_values(param, words, cli_mode):
    one_line_refusal(node_start(cli_mode, "efgcl_sim_bridge", "sim_bridge", param), words)


@pytest.mark.parametrize("driver", [("efgcl_sim_bridge", "sim_bridge"), ("efgcl_bullet_driver", "bullet_driver")])
def test_badinput_the_bullet_driver_refuses_a_zero_physics_rate_too(driver, cli_mode):
    one_line_refusal(node_start(cli_mode, *driver, "physics_rate:=0.0"), "is not a number in [1.0, 100000.0]")


@pytest.mark.parametrize(
    "node, param",
    [
        (("efgcl_recording", "mcap_recorder"), "include:=[ji]mu"),
        (("efgcl_recording", "mcap_recorder"), "exclude:=*bad"),
        (("efgcl_sim_bridge", "sim_bridge"), "mass_scale:=[1.0"),
        (("efgcl_policy_node", "policy_node"), "command:=[1.0"),
    ],
)
def test_badinput_a_parameter_value_that_is_not_yaml_is_one_line(node, param, cli_mode):
    """Round three: rcl's refusal of such a -p killed every node in rclpy.init with an RCLError traceback."""
    one_line_refusal(node_start(cli_mode, *node, param), f"Couldn't parse parameter override rule: '-p {param}'")


@pytest.mark.parametrize(
    "param, words",
    [
        ("stand_up_duration:=0.0", "stand_up_duration:=0.0"),
        ("command:=abc", "command:='abc' is not a number"),
        ("max_tilt:=.nan", "max_tilt"),
    ],
)
def test_badinput_policy_node_start_values(param, words, cli_mode):
    one_line_refusal(node_start(cli_mode, "efgcl_policy_node", "policy_node", f"policy:={STUDENT}", param), words)


@pytest.mark.parametrize(
    "param, words",
    [
        ("max_bag_duration:=.inf", "max_bag_duration"),
        ("max_bag_size:=-5", "max_bag_size:=-5"),
        ("max_bag_size:=1", "max_bag_size:=1 is below 65536 bytes"),
        ("topics:=[bad//name]", "'bad//name' is not a valid topic name"),
    ],
)
def test_badinput_recorder_start_values(tmp_path, param, words, cli_mode):
    output = f"output:={tmp_path / 'x.mcap'}"
    one_line_refusal(node_start(cli_mode, "efgcl_recording", "mcap_recorder", output, param), words)
    assert not (tmp_path / "x.mcap").exists()


def test_badinput_replay_values_and_recordings(tmp_path, cli_mode):
    from mcap.writer import Writer

    bag = ROOT / "bags" / "jump_nominal.mcap"
    for param, words in (
        ("rate:=.nan", "rate"),
        ("start_offset:=-1.0", "start_offset"),
        (f"bag:={tmp_path}", "not a bag folder"),
    ):
        one_line_refusal(node_start(cli_mode, "efgcl_recording", "mcap_replay", f"bag:={bag}", param), words)
    unknown = tmp_path / "unknown.mcap"
    with open(unknown, "wb") as f:
        w = Writer(f)
        w.start(profile="ros2")
        sid = w.register_schema("nosuch_msgs/msg/Thing", "ros2msg", b"int32 x\n")
        cid = w.register_channel("/thing", "cdr", sid)
        w.add_message(cid, log_time=1, data=b"\x00\x01\x00\x00\x05\x00\x00\x00", publish_time=1)
        w.finish()
    one_line_refusal(
        node_start(cli_mode, "efgcl_recording", "mcap_replay", f"bag:={unknown}"),
        "no message type nosuch_msgs/msg/Thing",
    )
    corrupt = tmp_path / "corrupt.mcap"
    data = bytearray(bag.read_bytes())
    for k in range(2000, 60000, 97):  # bytes inside the first chunks
        data[k] ^= 0xFF
    corrupt.write_bytes(bytes(data))
    one_line_refusal(
        node_start(cli_mode, "efgcl_recording", "mcap_replay", f"bag:={corrupt}"), "corrupt or truncated", "mcap_repair"
    )


@pytest.mark.ros
def test_badinput_bridge_parameter_service_refuses_and_the_reset_still_answers(tmp_path):
    """Values the bridge accepted through its parameter service and then died on at sim/reset."""
    domain = next_domain()
    bridge = Proc("efgcl_sim_bridge", "sim_bridge", domain, {"real_time_factor": 1.0}, tmp_path)
    tn = RosTestNode(domain)
    try:
        setp = tn.node.create_client(SetParameters, f"/{DEFAULT_DRIVER_NODE}/set_parameters")
        reset = tn.node.create_client(Trigger, "/sim/reset")
        tn.spin_until(lambda: setp.service_is_ready() and reset.service_is_ready(), 30, "the bridge's services")

        def call(client, request):
            future = client.call_async(request)
            tn.spin_until(future.done, 30, f"{client.srv_name} to answer")
            return future.result()

        def set_value(name, value):
            if isinstance(value, int) and not isinstance(value, bool):
                v = ParameterValue(type=ParameterType.PARAMETER_INTEGER, integer_value=value)
            elif isinstance(value, list):
                v = ParameterValue(type=ParameterType.PARAMETER_DOUBLE_ARRAY, double_array_value=value)
            else:
                v = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value)
            return call(setp, SetParameters.Request(parameters=[Parameter(name=name, value=v)])).results[0]

        for name, value, reason in (
            ("seed", -5, "not an integer"),
            ("joint_pos_noise", -0.1, "outside its physical range"),
            ("initial_joint_offset", float("nan"), "not finite"),
            ("mass_scale", -1.0, "outside its physical range"),
            ("friction_scale", float("nan"), "not finite"),
            ("motor_strength", float("inf"), "not finite"),
            ("gyro_bias", [1.0, 2.0], "needs 3 numbers"),
        ):
            result = set_value(name, value)
            assert not result.successful and reason in result.reason, (name, result.reason)
        assert set_value("mass_scale", 1.05).successful
        answer = call(reset, Trigger.Request())
        assert answer.success and "mass_scale=1.05" in answer.message
        assert bridge.popen.poll() is None, bridge.output()
    finally:
        code = bridge.stop(signal.SIGINT)
        tn.close()
    assert code == 0 and "Traceback" not in bridge.output(), bridge.output()[-2000:]


def test_gap_vocabulary_checks_values_and_file_entries():
    assert check_gap_value("gyro_bias", [0.01, 0, -0.01]) == (0.01, 0.0, -0.01)
    for name, value in (("mass_scale", 0.0), ("accel_noise", -1), ("imu_tilt", [0.1]), ("payload_mass", "1")):
        with pytest.raises(GapError):
            check_gap_value(name, value)
    check_gap_spec("payload_offset", [[-0.05, 0.05], 0.0, [0.0, 0.05]])
    for name, spec in (("mass_scale", [1.1, 0.9]), ("mass_scale", [0.9, 1.1, 1.2]), ("nosuch", 1.0)):
        with pytest.raises(GapError):
            check_gap_spec(name, spec)
    # every shipped campaign gap file stays inside the vocabulary's physical ranges
    for path in sorted((ROOT / "config" / "campaign").glob("*.yaml")):
        for name, spec in yaml.safe_load(path.read_text())[DEFAULT_DRIVER_NODE].items():
            check_gap_spec(name, spec)


def test_campaign_gap_files_stay_inside_training_or_name_their_excursions(tmp_path):
    """Every shipped gap file draws inside each student's training randomisation (its artifact's metadata,
    through the contract's vocabulary), or names the terms it draws beyond it in ``beyond_training:``."""
    from efgcl_tools.campaign import load_gap_file

    from efgcl_interface.artifact import load_artifact
    from efgcl_interface.gaps import beyond_training

    for path in sorted((ROOT / "config" / "campaign").glob("*.yaml")):
        ranges, named = load_gap_file(str(path))
        for task in ("jump", "backflip", "lateral_flip"):
            iface = load_artifact(str(ROOT / "policies" / f"{task}_student.pt")).interface
            beyond = beyond_training(ranges, iface.conventions["nominal_evaluation"], iface.control_dt)
            assert sorted(beyond) == sorted(named), (path.name, task, beyond)
    # a mass range wider than training is an excursion, with the two ranges in its reason
    iface = load_artifact(str(ROOT / "policies" / "jump_student.pt")).interface
    wide = beyond_training({"mass_scale": [0.5, 1.0]}, iface.conventions["nominal_evaluation"], iface.control_dt)
    assert wide == {"mass_scale": "[0.5, 1] beyond training's [0.9, 1.1]"}
    (tmp_path / "typo.yaml").write_text("sim_bridg:\n  mass_scale: 1.0\n")
    with pytest.raises(ValueError, match="unknown key \\['sim_bridg'\\]"):
        load_gap_file(str(tmp_path / "typo.yaml"))
    assert len(GAPS) == 17


def test_badinput_campaign_gap_files_and_flags_refused_before_any_process(tmp_path, cli_mode):
    def campaign(*args, domain=None):
        return run_cli(
            cli_mode, "efgcl_tools", "campaign", *args, *(["--domain", domain] if domain is not None else [])
        )

    files = {
        "list.yaml": "- 1\n- 2\n",
        "string.yaml": "just a string\n",
        "malformed.yaml": "driver: {mass_scale: [0.9,\n",
        "inf.yaml": "driver:\n  mass_scale: .inf\n",
        "negative_mass.yaml": "driver:\n  mass_scale: [-1.0, 1.0]\n",
        "negative_noise.yaml": "driver:\n  joint_pos_noise: -0.1\n",
        "huge.yaml": "driver:\n  gyro_bias: [" + ", ".join(["0.0"] * 20000) + "]\n",
    }
    out = tmp_path / "out"
    (tmp_path / "latin1.yaml").write_bytes("driver:\n  mass_scale: 1.0  # \u00e9t\u00e9\n".encode("latin-1"))
    one_line_refusal(
        campaign("--task", "jump", "--trials", 1, "--gaps", tmp_path / "latin1.yaml", "--out", out),
        f"gap file {tmp_path / 'latin1.yaml'}: not UTF-8 text",
    )
    for name, text in files.items():
        (tmp_path / name).write_text(text)
        proc = campaign("--task", "jump", "--trials", 1, "--gaps", tmp_path / name, "--out", out, domain=next_domain())
        one_line_refusal(proc, "gap file")
        assert len(proc.stderr) < 400, proc.stderr[:500]
    base = ("--gaps", GAPS_FILE, "--out", out)
    for extra, words in (
        (
            ("--task", "jump", "--policy", ROOT / "policies" / "backflip_student.pt", "--trials", 1),
            "a backflip student, not a jump one",
        ),
        (("--task", "jump", "--trials", 0), "--trials 0"),
        (("--task", "jump", "--trials", -3), "--trials -3"),
        (("--task", "jump", "--trials", 1, "--command", 5.0), "outside the student's trained range"),
        (("--task", "jump", "--trials", 1, "--seed", 10**16), "--seed"),
        (("--task", "jump", "--trials", 1, "--pd-rate", 300), "--pd-rate 300: PD rate 300 Hz: its period must be"),
        (("--task", "jump", "--trials", 1, "--pd-rate", 0), "--pd-rate 0"),
        (("--task", "jump", "--trials", 1, "--gap-set", "rotor_inertia_scale=-1"), "outside its physical range"),
        (("--task", "jump", "--trials", 1, "--gap-set", "rotor_inertia"), "needs NAME=VALUE"),
        (("--task", "jump", "--trials", 1, "--gap-set", "armature=0.5"), "unknown gap term 'armature'"),
    ):
        one_line_refusal(campaign(*extra, *base, domain=next_domain()), words)
    for bad in (300, -1):
        one_line_refusal(campaign("--task", "jump", "--trials", 1, *base, domain=bad), f"--domain {bad}")
    assert not (out / "summary.json").exists()
    # a term set by name on an engine that does not model it (round three: "not drawn", exit 0, and the
    # summary listed it under gap_set, which driver_requirements then wrote into the student as met)
    one_line_refusal(
        campaign(
            "--task",
            "jump",
            "--trials",
            1,
            "--gaps",
            GAPS_FILE,
            "--out",
            tmp_path / "rotor",
            "--driver",
            "bullet",
            "--gap-set",
            "rotor_inertia_scale=0.0",
        ),
        "--gap-set rotor_inertia_scale: the bullet driver does not model rotor_inertia_scale",
    )
    # an earlier campaign's results are kept unless --force
    used = tmp_path / "used"
    used.mkdir()
    (used / "summary.json").write_text("{}")
    one_line_refusal(campaign("--task", "jump", "--trials", 1, "--gaps", GAPS_FILE, "--out", used), "--force")
    assert (used / "summary.json").read_text() == "{}"


def test_badinput_demo_namespace_and_domain(cli_mode):
    for ns in ("1bad", "a//b", "../x", "x" * 300):
        proc = run_cli(cli_mode, "efgcl_tools", "demo", "--namespace", ns, "--domain", next_domain())
        one_line_refusal(proc, "is not a ROS namespace")
    one_line_refusal(run_cli(cli_mode, "efgcl_tools", "demo", "--domain", 300), "--domain 300")


def _ray_processes():
    """(pid, command) of every Ray process on this machine (GCS, raylet, agents, workers)."""
    found = []
    for pid in os.listdir("/proc"):
        try:
            cmd = Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        if pid.isdigit() and (cmd.startswith("ray::") or "raylet" in cmd or "gcs_server" in cmd):
            found.append((int(pid), cmd))
    return found


def _processes_on_domain(domain: int):
    found = []
    for pid in os.listdir("/proc"):
        if not pid.isdigit() or int(pid) == os.getpid():
            continue
        try:
            env = Path(f"/proc/{pid}/environ").read_bytes().split(b"\0")
            cmd = Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        # the whole command line: a trial recorder's node name comes after the install path, which is
        # long in a fresh clone under /tmp (cut at 160 characters, the name was lost and the test missed the trial)
        if f"ROS_DOMAIN_ID={domain}".encode() in env and "efgcl" in cmd:
            found.append((int(pid), cmd))
    return found


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.parametrize("jobs,runner", [(1, "processes"), (2, "processes"), (2, "ray")])
def test_fault_campaign_stopped_mid_trial_leaves_no_process(tmp_path, jobs, runner):
    """SIGTERM while a trial runs (its recorder, the bridge and the policy node up): the campaign stops
    every process it started before it exits; with --jobs 2 every job's graph, on both domains, also when the
    jobs are Ray tasks (cancelled: each task stops its job)."""
    domains = next_domains(jobs)  # the jobs' domains are --domain, --domain + 1
    domain = domains[0]
    assert domains == list(range(domain, domain + jobs))
    out = tmp_path / "killed"
    ray_before = _ray_processes()
    proc = subprocess.Popen(
        [
            executable("efgcl_tools", "campaign"),
            "--task",
            "jump",
            "--trials",
            "3",
            "--gaps",
            str(GAPS_FILE),
            "--out",
            str(out),
            "--record",
            "--domain",
            str(domain),
            "--jobs",
            str(jobs),
            "--runner",
            runner,
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )

    def running():  # every job's trial graph is up (recorder, driver, policy node): each job is mid-trial
        parts = ("mcap_recorder_trial", f"__node:={DEFAULT_DRIVER_NODE}", "__node:=policy_node")
        return all(all(any(p in c for _, c in _processes_on_domain(d)) for p in parts) for d in domains)

    try:
        deadline = time.monotonic() + 180
        while time.monotonic() < deadline and not running():  # (polled: the processes are the condition)
            assert proc.poll() is None, proc.stdout.read()
            time.sleep(0.2)
        assert running(), "no trial started"
        proc.send_signal(signal.SIGTERM)
        proc.wait(90)
    finally:
        if proc.poll() is None:
            proc.kill()
    left = [p for d in domains for p in _processes_on_domain(d)]
    left += [p for p in _ray_processes() if p not in ray_before]  # the local Ray instance's, with --runner ray
    for pid, _ in left:
        os.kill(pid, signal.SIGKILL)
    assert not left, left


@pytest.mark.ros  # a campaign's graph over DDS
def test_fault_a_campaign_stopped_after_a_trial_keeps_its_summary_and_force_clears_old_figures(tmp_path):
    """Round three: SIGTERM after trial 1 of 2 left no summary.json or report (and trial 1's recording was gone,
    as it succeeded); a --force over earlier results left their figures, linked from the new report."""
    domain = next_domain()
    out = tmp_path / "stopped"
    out.mkdir()
    (out / "success_vs_gap.png").write_bytes(b"an earlier campaign's figure")
    (out / "summary.json").write_text("{}")
    cmd = [executable("efgcl_tools", "campaign"), "--task", "jump", "--trials", "3", "--gaps", str(GAPS_FILE)]
    proc = subprocess.Popen(
        cmd + ["--gap-set", "mass_scale=1.0", "--out", str(out), "--force", "--domain", str(domain)],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    lines = []
    try:
        for line in proc.stdout:  # the campaign's own progress line for trial 1 is the event waited for
            lines.append(line)
            if line.startswith("[campaign] trial 1/3"):
                proc.send_signal(signal.SIGTERM)
                break
        # until it exits, within a bound: a campaign that hung in its stop (a signal inside Popen's wait lock:
        # test_processes.py) held this test, and CI, until the job's limit
        lines.append(proc.communicate(timeout=120)[0])
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 143, "".join(lines)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is False and summary["trials"] == 1 and summary["trials_planned"] == 3
    assert len(summary["records"]) == 1 and "metrics" in summary["records"][0]
    report = (out / "report.md").read_text()
    assert "Incomplete: stopped after 1 of 3 trials" in report
    # the file's gap ranges vary, so the figure is made anew (not the earlier campaign's bytes)
    assert (out / "success_vs_gap.png").read_bytes() != b"an earlier campaign's figure"
    assert "stopped after 1 of 3 trials" in "".join(lines)
    assert not _processes_on_domain(domain)
