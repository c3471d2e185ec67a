"""Every declared executable resolves through the ament index as `ros2 run` does and runs."""

import ast
import os
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from ament_index_python.packages import get_package_prefix

ROOT = Path(__file__).resolve().parents[3]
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
        "bad = sorted(m for m in ('rclpy', 'mujoco', 'efgcl_policy_node', 'efgcl_recording', 'efgcl_train', 'efgcl_sim_bridge') "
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


ROBOT_SIDE_FORBIDDEN = ("mujoco", "matplotlib", "efgcl_sim_bridge", "efgcl_train", "efgcl_tools")


SECOND_ENGINE_FORBIDDEN = ("mujoco", "efgcl_sim_bridge", "efgcl_train")


def test_the_bullet_driver_imports_no_bridge_code_and_no_mujoco():
    """efgcl_bullet_driver stands where a real robot's driver would: its package.xml, its modules and a process
    that loads all of them (the shared efgcl_driver_shell shell included) name neither the MuJoCo bridge nor
    MuJoCo nor training."""
    pkg = ROOT / "src" / "efgcl_bullet_driver"
    for package in ("efgcl_bullet_driver", "efgcl_driver_shell"):
        root = ROOT / "src" / package
        deps = {d.text for d in ET.parse(root / "package.xml").getroot() if d.tag.endswith("depend")}
        assert not [d for d in deps if any(f in d for f in SECOND_ENGINE_FORBIDDEN)], (package, deps)
        for path in sorted((root / package).glob("*.py")):
            bad = sorted(set(_imported(path)) & set(SECOND_ENGINE_FORBIDDEN))
            assert not bad, f"{path.name} imports {bad}"
    names = ", ".join(f"efgcl_bullet_driver.{m.stem}" for m in sorted((pkg / "efgcl_bullet_driver").glob("*.py")))
    code = (
        f"import sys, {names}, efgcl_driver_shell.driver_node; "
        f"bad = sorted(m for m in {SECOND_ENGINE_FORBIDDEN!r} if m in sys.modules); print(bad); sys.exit(1 if bad else 0)"
    )
    proc = subprocess.run(["python", "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr[-2000:]


def _imported(path: Path):
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            yield from (a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            yield node.module.split(".")[0]


@pytest.mark.parametrize("package", ["efgcl_policy_node", "efgcl_recording", "efgcl_estimator"])
def test_the_robot_side_needs_no_simulator_and_no_plotting(package):
    """efgcl_policy_node, efgcl_recording and efgcl_estimator are what runs on the robot: neither their package.xml nor any of
    their imports (lazy ones included) names MuJoCo, matplotlib, the simulator bridge, training or the
    workstation tools; and a process that loads every robot-side module ends with none of them imported."""
    pkg = ROOT / "src" / package
    deps = {d.text for d in ET.parse(pkg / "package.xml").getroot() if d.tag.endswith("depend")}
    assert not [d for d in deps if any(f in d for f in ROBOT_SIDE_FORBIDDEN)], deps
    modules = sorted((pkg / package).glob("*.py"))
    for path in modules:
        bad = sorted(set(_imported(path)) & set(ROBOT_SIDE_FORBIDDEN))
        assert not bad, f"{path.name} imports {bad}"
    names = ", ".join(f"{package}.{m.stem}" for m in modules if m.stem != "__init__")
    code = (
        f"import sys, {names}; "
        f"bad = sorted(m for m in {ROBOT_SIDE_FORBIDDEN!r} if m in sys.modules); print(bad); sys.exit(1 if bad else 0)"
    )
    proc = subprocess.run(["python", "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr[-2000:]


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
