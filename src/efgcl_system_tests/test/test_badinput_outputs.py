"""Bad input, round two (issue 23), the cases that lost a file: each through the real executable, each one
line and exit 2 before any work, and the file that was at risk unchanged afterwards.

Also mcap_repair on a corrupt chunk: CRCs checked, the intact chunks after it kept, the drop reported.
"""

import hashlib
import shutil
import signal
import subprocess
from pathlib import Path

import pytest
from cli import run_cli
from efgcl_testing.ros_harness import Proc, RosTestNode, executable, next_domain
from rclpy.duration import Duration
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from rosbag2_rules import check_recording
from rosbags.highlevel import AnyReader
from sensor_msgs.msg import JointState

from efgcl_interface.timebase import fill_stamp
from efgcl_recording.bag_writer import BagWriter
from efgcl_recording.mcap_io import qos_dict, ros2msg_schema

ROOT = Path(__file__).resolve().parents[3]
POLICIES = ROOT / "policies"


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def run(package, name, *args, cwd=None, timeout=120):
    return subprocess.run(
        [executable(package, name), *map(str, args)], capture_output=True, text=True, cwd=cwd, timeout=timeout
    )


def one_line_refusal(proc, *words):
    """Exit 2, no traceback, one line on stderr that says the words."""
    assert proc.returncode == 2, (proc.returncode, proc.stdout[-1500:], proc.stderr[-1500:])
    assert "Traceback" not in proc.stderr + proc.stdout, proc.stderr
    lines = [line for line in proc.stderr.strip().splitlines() if line.strip()]
    assert len(lines) == 1, lines
    for w in words:
        assert w in lines[0], (w, lines[0])


@pytest.fixture
def student(tmp_path):
    """A copy of the committed Jump student and its ONNX twin in a scratch folder."""
    for suffix in (".pt", ".onnx"):
        shutil.copy(POLICIES / f"jump_student{suffix}", tmp_path / f"jump_student{suffix}")
    return tmp_path / "jump_student.pt"


def test_badinput_export_onnx_refuses_to_write_over_its_input(student, cli_mode):
    before = digest(student)
    one_line_refusal(run_cli(cli_mode, "efgcl_train", "export_onnx", student, "--out", student), "ends in .onnx")
    one_line_refusal(
        run_cli(cli_mode, "efgcl_train", "export_onnx", student, "--out", student.with_suffix(".onnx")),
        "exists",
        "--force",
    )
    assert digest(student) == before
    twin = student.with_suffix(".onnx")
    one_line_refusal(
        run_cli(cli_mode, "efgcl_train", "export_onnx", twin, "--out", student.parent / "x.onnx"),
        "not a TorchScript student",
    )
    one_line_refusal(
        run_cli(
            cli_mode, "efgcl_train", "export_onnx", POLICIES / "jump_teacher.pt", "--out", student.parent / "t.onnx"
        ),
        "jump_teacher.pt",
    )
    ok = run_cli(cli_mode, "efgcl_train", "export_onnx", student, "--force", timeout=300)
    assert ok.returncode == 0, ok.stderr[-2000:]
    assert digest(student) == before and twin.stat().st_size > 100_000


def test_badinput_distill_refuses_a_student_zero_iterations_and_an_existing_student(tmp_path, student, cli_mode):
    teacher = POLICIES / "jump_teacher.pt"
    one_line_refusal(
        run_cli(cli_mode, "efgcl_train", "distill", student, "--out", tmp_path / "s.pt"), "not a teacher checkpoint"
    )
    for n in ("0", "-1"):
        proc = run_cli(cli_mode, "efgcl_train", "distill", teacher, "--out", tmp_path / "s.pt", "--iterations", n)
        assert proc.returncode == 2 and "iterations must be an integer >= 1" in proc.stderr, proc.stderr
    # no --out: the teacher's task names the default, and an existing student there is kept
    (tmp_path / "policies").mkdir()
    kept = tmp_path / "policies" / "jump_student.pt"
    shutil.copy(student, kept)
    before = digest(kept)
    one_line_refusal(
        run_cli(cli_mode, "efgcl_train", "distill", teacher, cwd=tmp_path), "policies/jump_student.pt exists", "--force"
    )
    backflip = POLICIES / "backflip_teacher.pt"
    proc = run_cli(cli_mode, "efgcl_train", "distill", backflip, "--iterations", "0", cwd=tmp_path)
    assert proc.returncode == 2  # refused before any work, and it would have written backflip_student.pt
    assert digest(kept) == before and not (tmp_path / "policies" / "backflip_student.pt").exists()


def test_badinput_evaluate_says_what_the_file_is(tmp_path, student, cli_mode):
    empty, text, cut = tmp_path / "empty.pt", tmp_path / "text.pt", tmp_path / "cut.pt"
    empty.write_bytes(b"")
    text.write_text("not a checkpoint\n")
    cut.write_bytes((POLICIES / "jump_teacher.pt").read_bytes()[:5000])
    for path in (empty, text, cut):
        one_line_refusal(run_cli(cli_mode, "efgcl_train", "evaluate", path), "not a readable checkpoint")
    one_line_refusal(run_cli(cli_mode, "efgcl_train", "evaluate", student), "not a teacher checkpoint")
    one_line_refusal(run_cli(cli_mode, "efgcl_train", "evaluate", tmp_path / "none.pt"), "does not exist")
    proc = run_cli(cli_mode, "efgcl_train", "evaluate", POLICIES / "jump_teacher.pt", "--episodes", "0")
    assert proc.returncode == 2 and "is not >= 1" in proc.stderr and "Traceback" not in proc.stderr


def _bag(path: Path, chunks: int = 6) -> int:
    """A recording of ``chunks`` small chunks (1,000 joint states each at most); returns the message count."""
    bag = BagWriter(path, chunk_size=30_000)
    bag.add_channel(
        "/joint_states", "sensor_msgs/msg/JointState", ros2msg_schema("sensor_msgs/msg/JointState"), [qos_dict()]
    )
    n = 0
    for i in range(chunks * 100):
        msg = JointState(
            name=[f"j{k}" for k in range(13)], position=[float(i)] * 13, velocity=[0.0] * 13, effort=[0.0] * 13
        )
        fill_stamp(msg.header.stamp, i * 1_000_000)
        bag.put("/joint_states", 10**12 + i * 1_000_000, serialize_message(msg))
        n += 1
    bag.close()
    return n


def test_fault_repair_checks_crcs_and_keeps_the_chunks_after_a_bad_one(tmp_path):
    from mcap.reader import make_reader

    src = tmp_path / "flipped.mcap"
    total = _bag(src)
    with open(src, "rb") as f:
        chunks = sorted(make_reader(f).get_summary().chunk_indexes, key=lambda c: c.chunk_start_offset)
    assert len(chunks) >= 4
    bad = chunks[1]
    data = bytearray(src.read_bytes())
    data[bad.chunk_start_offset + bad.chunk_length - 100] ^= 0x01  # one byte inside the second chunk's data
    src.write_bytes(bytes(data))
    out = tmp_path / "fixed.mcap"
    proc = run("efgcl_recording", "mcap_repair", src, out)
    assert proc.returncode == 1, proc.stdout + proc.stderr  # something was dropped: not a silent success
    assert "dropped 1 corrupt chunk" in proc.stderr and "Traceback" not in proc.stderr
    with AnyReader([out]) as reader:
        kept = [reader.deserialize(raw, c.msgtype).position[0] for c, _, raw in reader.messages()]
    in_bad_chunk = sum(
        1 for i in range(total) if bad.message_start_time <= 10**12 + i * 1_000_000 <= bad.message_end_time
    )
    assert in_bad_chunk > 0 and len(kept) == total - in_bad_chunk
    assert max(kept) == total - 1  # the chunks after the bad one are there
    check_recording(out)
    # the output exists now: a second repair does not replace it unless told
    one_line_refusal(run("efgcl_recording", "mcap_repair", src, out), "exists", "--force")
    one_line_refusal(run("efgcl_recording", "mcap_repair", src, src), "also the input")


@pytest.mark.ros
def test_badinput_recorder_keeps_an_existing_bag_and_two_recorders_cannot_share_a_file(tmp_path):
    domain = next_domain()
    existing = tmp_path / "old.mcap"
    _bag(existing, chunks=1)
    before = digest(existing)
    rec = Proc("efgcl_recording", "mcap_recorder", domain, {"output": str(existing)}, tmp_path)
    assert rec.popen.wait(60) == 2, rec.output()
    assert "exists" in rec.output() and "overwrite:=true" in rec.output() and "Traceback" not in rec.output()
    assert digest(existing) == before
    # two recorders, one path, both told to overwrite: the second is refused while the first writes
    shared = tmp_path / "shared.mcap"
    tn = RosTestNode(domain)
    first = Proc("efgcl_recording", "mcap_recorder", domain, {"output": str(shared)}, tmp_path)
    try:
        tn.spin_until(lambda: shared.exists() and shared.stat().st_size >= 8, 30, "the first recorder's header")
        second = Proc(
            "efgcl_recording", "mcap_recorder", next_domain(), {"output": str(shared), "overwrite": True}, tmp_path
        )
        assert second.popen.wait(60) == 2, second.output()
        assert "being written by another process" in second.output()
        pub = tn.node.create_publisher(
            JointState, "/joint_states", QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        )
        tn.wait_for_readers([pub], 30, "the first recorder")
        for i in range(50):
            pub.publish(JointState(name=["j"], position=[float(i)]))
            tn.spin_for(0.005)
        # every message acknowledged by the first recorder's reliable reader before the stop
        assert pub.wait_for_all_acked(Duration(seconds=30)), "the first recorder did not take every message"
    finally:
        assert first.stop(signal.SIGINT) == 0, first.output()
        tn.close()
    with AnyReader([shared]) as reader:
        got = [
            reader.deserialize(raw, c.msgtype).position[0]
            for c, _, raw in reader.messages()
            if c.topic == "/joint_states"
        ]
    assert got == [float(i) for i in range(50)]


def test_badinput_demo_keeps_an_existing_bag(tmp_path, cli_mode):
    bag = tmp_path / "mine.mcap"
    bag.write_bytes(b"precious")
    proc = run_cli(
        cli_mode, "efgcl_tools", "demo", "--task", "jump", "--bag", bag, "--domain", next_domain(), timeout=60
    )
    one_line_refusal(proc, "exists", "--force")
    assert bag.read_bytes() == b"precious"


def test_badinput_compare_on_a_corrupt_chunk_an_unwritable_out_and_a_split_folder(tmp_path, cli_mode):
    nominal, gap = ROOT / "bags" / "jump_nominal.mcap", ROOT / "bags" / "jump_gap.mcap"
    corrupt = tmp_path / "corrupt.mcap"
    data = bytearray(nominal.read_bytes())
    for k in range(2000, 60000, 97):
        data[k] ^= 0xFF
    corrupt.write_bytes(bytes(data))
    one_line_refusal(
        run_cli(cli_mode, "efgcl_tools", "compare", corrupt, gap, "--out", tmp_path / "r1"),
        "corrupt or truncated",
        "mcap_repair",
    )
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    one_line_refusal(
        run_cli(cli_mode, "efgcl_tools", "compare", nominal, gap, "--out", blocker / "report"),
        "--out",
        "Not a directory",
    )
    # a rosbag2 bag folder (metadata.yaml and its files) reads like the single file it holds
    folder = tmp_path / "split"
    folder.mkdir()
    shutil.copy(nominal, folder / "split_0.mcap")
    import yaml

    (folder / "metadata.yaml").write_text(
        yaml.safe_dump({"rosbag2_bagfile_information": {"relative_file_paths": ["split_0.mcap"]}})
    )
    ok = run_cli(
        cli_mode,
        "efgcl_tools",
        "compare",
        folder,
        gap,
        "--out",
        tmp_path / "r2",
        "--policy",
        POLICIES / "jump_student.pt",
    )
    assert ok.returncode == 0, ok.stderr[-1500:]
    assert (tmp_path / "r2" / "report.md").read_text().count("|") > 20
