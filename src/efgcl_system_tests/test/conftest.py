"""Shared test set-up: one torch thread (CI has 2 cores and runs DDS processes)."""

import os

# offscreen rendering (EGL, no display): MuJoCo reads this when it is first imported
os.environ.setdefault("MUJOCO_GL", "egl")

import torch

torch.set_num_threads(1)
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")


import time  # noqa: E402
from pathlib import Path  # noqa: E402

import pytest  # noqa: E402
from cli import MODES  # noqa: E402

ROOT = Path(__file__).resolve().parents[3]
# the tests and the tools they start name the repository's files from its root (policies/, config/, bags/), as a
# user in a checkout does; `colcon test` starts pytest in the package's build folder
os.chdir(ROOT)


def workspace_processes() -> dict:
    """pid -> command line of every process running one of this checkout's executables (install/ or the
    venv's console scripts): what a tool, node or benchmark of ours starts."""
    marks = (str(ROOT / "install") + "/", str(ROOT / ".venv" / "bin") + "/")
    found = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            argv = (entry / "cmdline").read_bytes().split(b"\0")
            state = (entry / "stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if state == "Z":
            continue  # exited, not yet reaped by its parent
        line = " ".join(a.decode(errors="replace") for a in argv if a)
        if any(m in line for m in marks) and "pytest" not in line:
            found[int(entry.name)] = line
    return found


@pytest.fixture(autouse=True)
def no_process_left(request):
    """The bad-input and fault catalogue: after every case no process it started is left (issue 23). A
    process that is still stopping gets 10 s to go; one still there fails the case by its command line."""
    if not request.module.__name__.rsplit(".", 1)[-1].startswith(("test_badinput", "test_fault")):
        yield
        return
    before = set(workspace_processes())
    yield
    deadline = time.monotonic() + 10.0
    while True:
        left = {pid: cmd for pid, cmd in workspace_processes().items() if pid not in before}
        if not left or time.monotonic() > deadline:
            break
        time.sleep(0.1)
    assert not left, "processes left behind: " + "; ".join(f"{pid}: {cmd[:200]}" for pid, cmd in left.items())


@pytest.fixture
def domain():
    """A ROS domain of the test's own (efgcl_testing.ros_harness.next_domain)."""
    from efgcl_testing.ros_harness import next_domain

    return next_domain()


@pytest.fixture
def procs():
    """Processes a test starts (efgcl_testing.ros_harness.Proc); stopped when it ends, whatever happened."""
    started = []
    yield started
    for p in started:
        p.stop()


@pytest.fixture(scope="session")
def untrained_artifact(tmp_path_factory):
    """An exported, untrained student: the node logic does not need a good policy."""
    from efgcl_train.env import EnvConfig, KleiynEnv
    from efgcl_train.export import export_student
    from efgcl_train.student import StudentPolicy

    env = KleiynEnv(EnvConfig(num_envs=1, truncate_first_episode=False))
    torch.manual_seed(0)
    path = tmp_path_factory.mktemp("policy") / "untrained.pt"
    export_student(StudentPolicy(34, 5, 13, 2), env.interface, 5, str(path))
    return path


@pytest.fixture(params=MODES)
def cli_mode(request):
    """A refusal test's two runs: in this process through the entry point (unit tier), and the real executable
    (the full suite; marked cli). src/efgcl_system_tests/test/cli.py."""
    return request.param
