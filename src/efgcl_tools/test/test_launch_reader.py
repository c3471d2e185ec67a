"""The pip-only launch reader means what `ros2 launch` (launch / launch_ros jazzy) means, and refuses by name
what it does not read (src/efgcl_system_tests/test/launch_rules.py holds its accepted set to launch_ros's parsers)."""

import pytest
from efgcl_tools.launch_xml import LaunchFileError, read_launch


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
