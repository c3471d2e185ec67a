"""Packaging that Jazzy's tools read: `colcon test` runs the packages' own tests, package.xml declares them."""

import re
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
PACKAGES = sorted(p.parent for p in (ROOT / "src").glob("*/package.xml"))


@pytest.mark.slow
def test_colcon_test_runs_the_package_tests(tmp_path):
    build = tmp_path / "build"
    run = subprocess.run(
        [
            "colcon",
            "--log-base",
            str(tmp_path / "log"),
            "test",
            "--base-paths",
            str(ROOT / "src"),
            "--build-base",
            str(build),
            "--install-base",
            str(ROOT / "install"),
            "--packages-select",
            "kleiyn_description",
            "efgcl_interface",
            "efgcl_policy_node",
            "efgcl_recording",
            "efgcl_tools",
            "efgcl_driver_shell",
            "efgcl_sim_bridge",
            "efgcl_bullet_driver",
            "efgcl_estimator",
            "efgcl_train",
        ],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=ROOT,
    )
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
    result = subprocess.run(
        ["colcon", "test-result", "--test-result-base", str(build), "--all"], capture_output=True, text=True, timeout=60
    )
    assert result.returncode == 0, result.stdout  # colcon test exits 0 on failures; test-result does not
    summary = next(line for line in result.stdout.splitlines() if line.startswith("Summary:"))
    tests = int(summary.split()[1])
    assert tests >= 6 and "0 errors, 0 failures" in summary, summary


@pytest.mark.slow
def test_colcon_test_reaches_the_system_tests_and_so_nearly_every_test(tmp_path):
    """The suite's tests that span packages belong to efgcl_system_tests: `colcon test` collects them from it
    (here with --collect-only: running them is the suite itself), and with the packages' own tests that is every
    test pytest collects from the repository."""
    build = tmp_path / "build"
    run = subprocess.run(
        ["colcon", "--log-base", str(tmp_path / "log"), "test", "--base-paths", str(ROOT / "src"),
         "--build-base", str(build), "--install-base", str(ROOT / "install"),
         "--packages-select", "efgcl_system_tests", "--pytest-args", "--collect-only", "-q"],
        capture_output=True, text=True, timeout=600, cwd=tmp_path,
    )  # fmt: skip
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
    log = next((tmp_path / "log").glob("test_*/efgcl_system_tests/stdout_stderr.log")).read_text()
    collected = int(re.search(r"(\d+) tests? collected", log).group(1))
    everything = subprocess.run(
        [sys.executable, "-m", "pytest", "--collect-only", "-q", "-p", "no:cacheprovider"],
        capture_output=True, text=True, timeout=600, cwd=ROOT,
    )  # fmt: skip
    total = int(re.search(r"(\d+) tests? collected", everything.stdout).group(1))
    own_dirs = [str(p / "test") for p in PACKAGES if (p / "test").is_dir() and p.name != "efgcl_system_tests"]
    packages = subprocess.run(
        [sys.executable, "-m", "pytest", "--collect-only", "-q", "-p", "no:cacheprovider", *own_dirs],
        capture_output=True, text=True, timeout=600, cwd=ROOT,
    )  # fmt: skip
    own = int(re.search(r"(\d+) tests? collected", packages.stdout).group(1))  # the packages' own, colcon's above
    # every test of the repository belongs to a package that colcon tests
    assert collected > 0 and own > 0 and collected + own == total, (collected, own, total)


@pytest.mark.parametrize("pkg", PACKAGES, ids=lambda p: p.name)
def test_packages_with_tests_declare_pytest(pkg):
    xml = ET.parse(pkg / "package.xml").getroot()
    if (pkg / "test").is_dir():
        assert "python3-pytest" in [d.text for d in xml.findall("test_depend")]
        assert '"test": ["pytest"]' in (pkg / "setup.py").read_text()  # what colcon looks for to run pytest


# which roles a role's run-time dependencies may name (docs/architecture.md): the contract below everything, each
# role beside itself, the workstation and the launch files above the roles they start, nothing above the tools
MAY_DEPEND_ON = {
    "contract": {"contract"},
    "robot side": {"contract", "robot side"},
    "simulated drivers": {"contract", "simulated drivers"},
    "training": {"contract", "training"},
    "launch files": {"contract", "robot side", "simulated drivers"},
    "workstation tools": {"contract", "robot side", "simulated drivers", "training", "launch files"},
    "test support": set(),
    "tests": {"contract", "robot side", "simulated drivers", "training", "launch files", "workstation tools",
              "test support"},
}  # fmt: skip


def test_the_packages_depend_as_docs_architecture_md_draws():
    """docs/architecture.md's table names every package's role; every package.xml's dependencies on this
    workspace's packages (exec and test alike, test support aside) keep to the roles' rules."""
    text = (ROOT / "docs" / "architecture.md").read_text()
    roles = dict(re.findall(r"^\| `([a-z_]+)` \| ([a-z ]+) \|", text, flags=re.M))
    assert set(roles) == {p.name for p in PACKAGES}, "docs/architecture.md's table and src/ differ"
    assert set(roles.values()) <= set(MAY_DEPEND_ON), set(roles.values()) - set(MAY_DEPEND_ON)
    wrong = []
    for pkg in PACKAGES:
        for dep in ET.parse(pkg / "package.xml").getroot():
            if dep.tag.endswith("depend") and dep.text in roles and dep.text != pkg.name:
                allowed = MAY_DEPEND_ON[roles[pkg.name]] | ({"test support"} if dep.tag == "test_depend" else set())
                if roles[dep.text] not in allowed:
                    wrong.append(f"{pkg.name} ({roles[pkg.name]}) -> {dep.text} ({roles[dep.text]})")
    assert not wrong, wrong
