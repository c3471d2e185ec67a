"""One description of the graph: the launch files resolve in the install space, and the pip-only demo
starts exactly what sim.launch.xml describes."""

import json
import os
import subprocess
from pathlib import Path

import pytest
import yaml
from ament_index_python.packages import get_package_prefix, get_package_share_directory
from efgcl_testing.ros_harness import executable, next_domain
from efgcl_tools.launch_xml import ACCEPTED, REQUIRED, LaunchFileError, read_launch
from launch_rules import RULES, LaunchRuleError, check_launch_file

from efgcl_interface.command import DEFAULT_DRIVER_NODE

SHARE = Path(get_package_share_directory("efgcl_bringup"))
LAUNCH_FILES = sorted((SHARE / "launch").glob("*.launch.xml"))


def test_both_launch_files_are_installed():
    assert [p.name for p in LAUNCH_FILES] == ["robot.launch.xml", "sim.launch.xml"]


@pytest.mark.parametrize("path", LAUNCH_FILES, ids=lambda p: p.name)
@pytest.mark.parametrize("arguments", [{}, {"namespace": "robot1", "record": "false", "task": "backflip"}])
def test_every_node_executable_parameter_file_and_remap_resolves(path, arguments):
    nodes = read_launch(str(path), arguments)
    assert nodes, path
    for spec in nodes:
        exe = Path(get_package_prefix(spec.package)) / "lib" / spec.package / spec.executable
        assert exe.is_file() and os.access(exe, os.X_OK), exe
        for f in spec.param_files:
            data = yaml.safe_load(Path(f).read_text())
            assert any(key in (spec.name, f"/**/{spec.name}") for key in data), (f, list(data))
        for name, value in spec.params:
            if name == "policy":
                assert Path(value).is_file(), value  # the student comes from the install space
        for src, dst in spec.remaps:
            assert src.startswith("/") and dst and not dst.startswith("/"), (src, dst)
        if arguments.get("namespace"):
            assert spec.namespace == "/robot1"
    names = [n.name for n in nodes]
    assert ("mcap_recorder" in names) == (arguments.get("record", "true") == "true")


@pytest.mark.parametrize("path", LAUNCH_FILES, ids=lambda p: p.name)
def test_launch_files_parse_under_launch_ros_jazzy_rules(path):
    """`ros2 launch efgcl_bringup ...` on Jazzy: every element and attribute is one launch_ros reads."""
    check_launch_file(path)


def test_the_launch_rules_refuse_what_ros2_launch_refuses(tmp_path):
    """The judge can fail: the conditional <param> that sim.launch.xml had is what launch_ros jazzy raised on."""
    cases = {
        '<node pkg="p" exec="e"><param name="a" value="1" if="true"/></node>': "raises 'Unexpected attribute",
        '<node pkg="p" exec="e"><remap from="a" to="b" unless="x"/></node>': "raises 'Unexpected attribute",
        '<node pkg="p" exec="e" respwan="true"/>': "ignores them in silence",
        '<node pkg="p"/>': "required attribute",
        '<node pkg="p" exec="e"><param name="a"/></node>': "either a value attribute",
        '<arg name="a" default="$(nosuch x)"/>': "unknown substitution",
    }
    for body, match in cases.items():
        f = tmp_path / "x.launch.xml"
        f.write_text(f"<launch>{body}</launch>")
        with pytest.raises(LaunchRuleError, match=match):
            check_launch_file(f)


def test_the_reader_accepts_only_what_launch_ros_jazzy_reads():
    for tag, (attributes, children) in ACCEPTED.items():
        assert tag in RULES, tag
        assert attributes <= RULES[tag].attributes, (tag, attributes - RULES[tag].attributes)
        assert children <= RULES[tag].children, (tag, children - RULES[tag].children)
    for tag, required in REQUIRED.items():
        assert set(RULES[tag].required) <= set(required), tag  # the reader asks at least what launch requires


def test_sim_launch_starts_the_driver_its_driver_argument_names():
    """driver:=mujoco|bullet picks the simulated driver's package through $(if $(equals ...)), as launch does;
    the node keeps the name the tools and parameter files know; pd_rate reaches it as pd_rate_hz."""
    sim = SHARE / "launch" / "sim.launch.xml"
    for driver, package, executable_name in (
        ("mujoco", "efgcl_sim_bridge", "sim_bridge"),
        ("bullet", "efgcl_bullet_driver", "bullet_driver"),
    ):
        node = read_launch(str(sim), {"driver": driver, "pd_rate": "500.0"})[0]
        assert (node.package, node.executable, node.name) == (package, executable_name, DEFAULT_DRIVER_NODE)
        assert ("pd_rate_hz", "500.0") in node.params
    assert read_launch(str(sim))[0].package == "efgcl_sim_bridge"  # the default: the students' own physics
    with pytest.raises(LaunchFileError, match="argument 'driver' value 'ode' is not one of"):
        read_launch(str(sim), {"driver": "ode"})


@pytest.mark.parametrize(
    "text, expected",
    [
        ("$(equals a a)", "true"),
        ("$(equals a b)", "false"),
        ("$(equals True 1)", "true"),  # booleans compare as booleans
        ("$(equals 1.0 1)", "true"),  # numbers as numbers
        ("$(if $(equals $(var x) y) then else)", "then"),
        ("$(if false then)", ""),
        ("pre-$(var x)-post", "pre-y-post"),
    ],
)
def test_the_readers_substitutions_evaluate_as_launchs(tmp_path, text, expected):
    f = tmp_path / "x.launch.xml"
    f.write_text(f'<launch><arg name="x" default="y"/><node pkg="p" exec="e" name="{text}"/></launch>')
    assert read_launch(str(f))[0].name == expected


def test_the_reader_refuses_what_it_does_not_understand(tmp_path):
    bad = tmp_path / "x.launch.xml"
    bad.write_text('<launch><include file="other.launch.xml"/></launch>')
    with pytest.raises(LaunchFileError, match="include"):
        read_launch(str(bad))
    with pytest.raises(LaunchFileError, match="unknown launch arguments"):
        read_launch(str(LAUNCH_FILES[1]), {"tsak": "jump"})
    for text in ("$(if maybe a b)", "$(equals a)", "$(env HOME)", "$(var x"):
        bad.write_text(f'<launch><arg name="x" default="y"/><node pkg="p" exec="e" name="{text}"/></launch>')
        with pytest.raises(LaunchFileError):
            read_launch(str(bad))


@pytest.mark.ros
def test_the_installed_demo_runs_outside_the_repository_and_starts_the_launch_files_graph(tmp_path):
    env = dict(os.environ, EFGCL_ROOT=str(tmp_path))
    proc = subprocess.run(
        [executable("efgcl_tools", "demo"), "--task", "jump", "--domain", str(next_domain())],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert (tmp_path / "bags" / "demo_jump.mcap").stat().st_size > 10000
    graph = json.loads((tmp_path / "out" / "demo_logs" / "demo_jump" / "graph.json").read_text())
    assert Path(graph["launch_file"]) == SHARE / "launch" / "sim.launch.xml"
    expected = [
        (s.package, s.executable, s.name, s.ros_args()) for s in read_launch(graph["launch_file"], graph["arguments"])
    ]
    started = [(n["package"], n["executable"], n["name"], n["args"]) for n in graph["nodes"]]
    assert started == expected and len(started) == 3
