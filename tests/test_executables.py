"""Every declared executable resolves through the ament index as `ros2 run` does and runs."""

import ast
import os
import subprocess
from pathlib import Path

import pytest
from ament_index_python.packages import get_package_prefix

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = sorted(p.name for p in (ROOT / "src").iterdir() if (p / "package.xml").exists())


def declared_executables(package: str):
    """console_scripts names from the package's setup.py, read without running it."""
    tree = ast.parse((ROOT / "src" / package / "setup.py").read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Dict):
            for key, value in zip(node.keys, node.values):
                if isinstance(key, ast.Constant) and key.value == "console_scripts":
                    return [ast.literal_eval(e).split("=")[0].strip() for e in value.elts]
    return []


CASES = [(pkg, exe) for pkg in PACKAGES for exe in declared_executables(pkg)]


def test_contract_package_imports_without_ros_or_mujoco():
    """efgcl_interface is the contract: importable with numpy and torch alone."""
    code = (
        "import sys, efgcl_interface.policy, efgcl_interface.timebase, efgcl_interface.topics, "
        "efgcl_interface.success, efgcl_interface.artifact; "
        "bad = sorted(m for m in ('rclpy', 'mujoco', 'efgcl_policy_node', 'efgcl_train', 'efgcl_sim_bridge') "
        "if m in sys.modules); print(bad); sys.exit(1 if bad else 0)"
    )
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src" / "efgcl_interface"))
    proc = subprocess.run(["python", "-c", code], capture_output=True, text=True, env=env)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_training_does_not_depend_on_the_node_package():
    """Dependencies point from the nodes and training to the contract, never training -> nodes."""
    for path in (ROOT / "src" / "efgcl_train").rglob("*.py"):
        assert "efgcl_policy_node" not in path.read_text(), path
    assert "<exec_depend>efgcl_policy_node</exec_depend>" not in (ROOT / "src/efgcl_train/package.xml").read_text()


def test_packages_are_in_the_ament_index():
    for pkg in PACKAGES:
        prefix = Path(get_package_prefix(pkg))
        assert (prefix / "share" / pkg / "package.xml").exists()


@pytest.mark.slow
@pytest.mark.parametrize("package,executable", CASES, ids=[f"{p}/{e}" for p, e in CASES])
def test_executable_runs_like_ros2_run(package, executable):
    path = Path(get_package_prefix(package)) / "lib" / package / executable
    assert path.is_file(), f"{path} missing: rebuild with colcon"
    assert os.access(path, os.X_OK), f"{path} is not executable"
    proc = subprocess.run([str(path), "--help"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "usage" in proc.stdout.lower()


def test_env_sh_puts_the_training_tools_on_path():
    """The README's training commands are bare names after `. ./env.sh`."""
    tools = declared_executables("efgcl_train")
    out = subprocess.run(
        ["bash", "-c", ". ./env.sh && for t in " + " ".join(tools) + "; do command -v $t; done"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=30,
    )
    found = out.stdout.split()
    assert [Path(f).name for f in found] == tools, out.stderr
    assert all(Path(f).parent == Path(get_package_prefix("efgcl_train")) / "lib" / "efgcl_train" for f in found)
