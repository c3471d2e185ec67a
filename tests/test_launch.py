"""One description of the graph: the launch files resolve in the install space, and the pip-only demo
starts exactly what sim.launch.xml describes."""

import json
import os
import subprocess
from pathlib import Path

import pytest
import yaml
from ament_index_python.packages import get_package_prefix, get_package_share_directory
from launch_rules import RULES, LaunchRuleError, check_launch_file

from efgcl_policy_node.launch_xml import ACCEPTED, REQUIRED, LaunchFileError, read_launch
from ros_harness import executable, next_domain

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


def _launch(tmp_path, body, **arguments):
    f = tmp_path / "t.launch.xml"
    f.write_text(f"<launch>{body}</launch>")
    return read_launch(str(f), arguments)


def test_the_reader_means_what_ros2_launch_means(tmp_path):
    """Namespaces, scoping, conditions, prefix splitting and parameter order as launch / launch_ros jazzy."""
    node = '<node pkg="efgcl_policy_node" exec="policy_node" name="n"/>'
    # a relative push appends, an absolute one replaces; a node's absolute namespace replaces the pushed one
    specs = _launch(
        tmp_path,
        f'<push-ros-namespace namespace="a"/><group><push-ros-namespace namespace="b"/>{node}'
        f'</group><group><push-ros-namespace namespace="/c"/>{node}</group>'
        '<node pkg="p" exec="e" namespace="/abs"/><node pkg="p" exec="e" namespace="rel"/>' + node,
    )
    assert [s.namespace for s in specs] == ["/a/b", "/c", "/abs", "/a/rel", "/a"]
    # no name attribute: the node keeps its own name (no __node remap); no namespace at all: no __ns
    (bare,) = _launch(tmp_path, '<node pkg="p" exec="e"/>')
    assert bare.name is None and bare.namespace is None and bare.ros_args() == ["--ros-args"]
    # a group scopes its args and namespace unless scoped="false"; forwarding="false" starts it empty
    with pytest.raises(LaunchFileError, match="'x' does not exist"):
        _launch(tmp_path, '<group><arg name="x" default="1"/></group><node pkg="p" exec="$(var x)"/>')
    (s,) = _launch(
        tmp_path,
        '<group scoped="false"><arg name="x" default="e"/><push-ros-namespace namespace="n"/>'
        '</group><node pkg="p" exec="$(var x)"/>',
    )
    assert s.executable == "e" and s.namespace == "/n"
    with pytest.raises(LaunchFileError, match="'y' does not exist"):
        _launch(
            tmp_path, '<arg name="y" default="1"/><group forwarding="false"><node pkg="p" exec="$(var y)"/></group>'
        )
    # conditions: true/1/false/0 after strip and lower; anything else is an error, as in launch
    assert len(_launch(tmp_path, '<node pkg="p" exec="e" if=" TRUE "/><node pkg="p" exec="f" unless="1"/>')) == 1
    with pytest.raises(LaunchFileError, match="not one of true"):
        _launch(tmp_path, '<node pkg="p" exec="e" if="yes"/>')
    # launch-prefix split like a shell (shlex), not on spaces
    (s,) = _launch(
        tmp_path, """<node pkg="p" exec="e" launch-prefix="nice -n 5 sh -c 'exec &quot;$0&quot; &quot;$@&quot;'"/>"""
    )
    assert s.prefix == ["nice", "-n", "5", "sh", "-c", 'exec "$0" "$@"']
    # parameters in document order: a value after a file wins over it, a file after a value wins over it
    (s,) = _launch(
        tmp_path,
        '<node pkg="p" exec="e"><param name="a" value="1"/><param from="f.yaml"/><param name="b" value="2"/></node>',
    )
    assert s.ros_args() == ["--ros-args", "-p", "a:=1", "--params-file", "f.yaml", "-p", "b:=2"]
    # a command-line argument is a launch configuration from the start: the default is not used
    (s,) = _launch(tmp_path, '<arg name="x" default="d"/><node pkg="p" exec="$(var x)"/>', x="given")
    assert s.executable == "given"


def test_the_reader_refuses_by_name_what_it_does_not_read(tmp_path):
    cases = {
        '<node pkg="p" exec="e" respawn="true"/>': r"\['respawn'\] not supported",
        '<node pkg="p" exec="e" args="--x"/>': r"\['args'\] not supported",
        '<node pkg="p" exec="e"><param name="a" value="1" if="true"/></node>': r"\['if'\] not supported",
        '<node pkg="p"/>': r"required attribute\(s\) \['exec'\] missing",
        '<remap from="a" to="b"/>': "element <remap> inside <launch>",
        '<node pkg="p" exec="$(command ls)"/>': r"substitution \$\(command ls\) is not supported",
        '<arg name="a" default="1" if="true" unless="true"/>': "simultaneously",
        '<arg name="a"/>': "required launch argument 'a' was not provided",
        '<push-ros-namespace namespace="9bad"/>': "namespace '/9bad' is invalid",
    }
    for body, match in cases.items():
        with pytest.raises(LaunchFileError, match=match):
            _launch(tmp_path, body)


def test_the_reader_refuses_what_it_does_not_understand(tmp_path):
    bad = tmp_path / "x.launch.xml"
    bad.write_text('<launch><include file="other.launch.xml"/></launch>')
    with pytest.raises(LaunchFileError, match="include"):
        read_launch(str(bad))
    with pytest.raises(LaunchFileError, match="unknown launch arguments"):
        read_launch(str(LAUNCH_FILES[1]), {"tsak": "jump"})


@pytest.mark.ros
def test_the_installed_demo_runs_outside_the_repository_and_starts_the_launch_files_graph(tmp_path):
    env = dict(os.environ, EFGCL_ROOT=str(tmp_path))
    proc = subprocess.run(
        [executable("efgcl_policy_node", "demo"), "--task", "jump", "--domain", str(next_domain())],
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
