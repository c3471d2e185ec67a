"""Shared test set-up: one torch thread (CI has 2 cores and runs DDS processes)."""

import os

# offscreen rendering (EGL, no display): MuJoCo reads this when it is first imported
os.environ.setdefault("MUJOCO_GL", "egl")

import torch

torch.set_num_threads(1)
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")


import pytest  # noqa: E402


@pytest.fixture
def domain():
    """A ROS domain of the test's own (ros_harness.next_domain)."""
    from ros_harness import next_domain

    return next_domain()


@pytest.fixture
def procs():
    """Processes a test starts (ros_harness.Proc); stopped when it ends, whatever happened."""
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
