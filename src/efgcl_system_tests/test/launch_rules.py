"""What `ros2 launch` (launch / launch_xml / launch_ros, branch jazzy) reads of an XML launch file, written
from their sources, to hold our launch files and our pip-only reader to it.

Per element: the attributes its ``parse`` reads (``entity.get_attr``), the child elements it reads, and
whether it calls ``assert_entity_completely_parsed()`` (then any other attribute or child raises
"Unexpected attribute(s) found in ..."; elsewhere an unread attribute is ignored in silence). Sources:

- launch/launch/action.py ``Action.parse``: ``if``, ``unless`` (not both) for every action.
- launch/launch/frontend/parser.py ``parse_description``: ``<launch deprecated>``; children are actions.
- launch/launch/actions/declare_launch_argument.py: ``<arg name default description>``, ``<choice value>``.
- launch/launch/actions/group_action.py: ``<group scoped forwarding>``, ``<keep name value>`` (strict).
- launch_ros/launch_ros/actions/push_ros_namespace.py: ``push_ros_namespace`` / ``push-ros-namespace``.
- launch/launch/actions/execute_process.py ``ExecuteProcess.parse`` (ignore=['cmd'] from Node):
  ``cwd name on_exit launch-prefix output respawn respawn_max_retries respawn_delay sigkill_timeout
  sigterm_timeout shell emulate_tty``, ``<env name value>`` (strict).
- launch_ros/launch_ros/actions/node.py ``Node.parse``: ``args ros_args node-name name exec_name pkg exec
  namespace``, ``<remap from to>`` (strict), ``<param>`` via ``parse_nested_parameters`` (strict:
  ``name value type`` and nested ``<param>``, or ``from allow_substs``).
- launch_xml/launch_xml/entity.py: ``get_attr`` also reads ``NAME-sep``; ``assert_entity_completely_parsed``.
- substitutions exposed (``expose_substitution``): launch/launch/substitutions/*.py and
  launch_ros/launch_ros/substitutions/*.py.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import FrozenSet, List

ACTION = frozenset({"if", "unless"})
EXECUTE_PROCESS = frozenset(
    {
        "cwd",
        "name",
        "on_exit",
        "launch-prefix",
        "output",
        "respawn",
        "respawn_max_retries",
        "respawn_delay",
        "sigkill_timeout",
        "sigterm_timeout",
        "shell",
        "emulate_tty",
    }
)
ACTIONS = frozenset(
    {
        "arg",
        "group",
        "push_ros_namespace",
        "push-ros-namespace",
        "node",
        "executable",
        "include",
        "let",
        "log",
        "set_env",
        "unset_env",
        "append_env",
        "reset_env",
        "reset",
        "shutdown",
        "timer",
        "node_container",
        "load_composable_node",
        "set_parameter",
        "set_remap",
        "set_parameters_from_file",
        "set_use_sim_time",
        "ros_timer",
        "set_ros_log_dir",
        "lifecycle_node",
    }
)
SUBSTITUTIONS = frozenset(
    {
        "var",
        "env",
        "command",
        "eval",
        "find-exec",
        "anon",
        "not",
        "and",
        "or",
        "any",
        "all",
        "equals",
        "not-equals",
        "if",
        "file-content",
        "dirname",
        "filename",
        "launch_log_dir",
        "log_dir",
        "find-pkg-share",
        "find-pkg-prefix",
        "exec-in-pkg",
        "param",
    }
)


@dataclass(frozen=True)
class Rule:
    attributes: FrozenSet[str]
    children: FrozenSet[str]
    strict: bool = False  # assert_entity_completely_parsed()
    required: tuple = ()


RULES = {
    "launch": Rule(frozenset({"deprecated"}), ACTIONS),
    "arg": Rule(ACTION | {"name", "default", "description"}, frozenset({"choice"}), required=("name",)),
    "choice": Rule(frozenset({"value"}), frozenset(), required=("value",)),
    "group": Rule(ACTION | {"scoped", "forwarding"}, ACTIONS | {"keep"}),
    "keep": Rule(frozenset({"name", "value"}), frozenset(), strict=True, required=("name", "value")),
    "push_ros_namespace": Rule(ACTION | {"namespace"}, frozenset(), required=("namespace",)),
    "push-ros-namespace": Rule(ACTION | {"namespace"}, frozenset(), required=("namespace",)),
    "node": Rule(
        ACTION | EXECUTE_PROCESS | {"args", "ros_args", "node-name", "name", "exec_name", "pkg", "exec", "namespace"},
        frozenset({"remap", "param", "env"}),
        required=("exec",),
    ),
    "remap": Rule(frozenset({"from", "to"}), frozenset(), strict=True, required=("from", "to")),
    "env": Rule(frozenset({"name", "value"}), frozenset(), strict=True, required=("name", "value")),
    "param": Rule(frozenset({"name", "value", "type", "from", "allow_substs"}), frozenset({"param"}), strict=True),
}


class LaunchRuleError(ValueError):
    """What `ros2 launch` jazzy would raise on this file, or an attribute it would ignore in silence."""


def _read(attributes: FrozenSet[str]) -> FrozenSet[str]:
    return attributes | {f"{a}-sep" for a in attributes}


def check_substitutions(text: str, where: str) -> None:
    for name in re.findall(r"\$\(\s*([A-Za-z_\-]+)", text):
        if name not in SUBSTITUTIONS:
            raise LaunchRuleError(f"{where}: unknown substitution $({name} ...)")


def check_element(el, parent: str, path: str) -> None:
    where = f"{path}/<{el.tag}>"
    if el.tag not in RULES or el.tag not in RULES[parent].children:
        raise LaunchRuleError(f"{where}: <{el.tag}> is not read inside <{parent}>")
    rule = RULES[el.tag]
    unread = sorted(set(el.attrib) - _read(rule.attributes))
    if unread:
        what = "raises 'Unexpected attribute(s) found'" if rule.strict else "ignores them in silence"
        raise LaunchRuleError(f"{where}: attribute(s) {unread} are not read: launch jazzy {what}")
    missing = [a for a in rule.required if a not in el.attrib]
    if missing:
        raise LaunchRuleError(f"{where}: required attribute(s) {missing} missing (AttributeError)")
    if "if" in el.attrib and "unless" in el.attrib:
        raise LaunchRuleError(f"{where}: if and unless conditions can't be used simultaneously")
    if el.tag == "param" and parent == "node":
        has_name, has_from = "name" in el.attrib, "from" in el.attrib
        if has_name == has_from:
            raise LaunchRuleError(f"{where}: a param needs exactly one of name and from")
        if has_from and (set(el.attrib) - {"from", "allow_substs"} or len(el)):
            raise LaunchRuleError(f"{where}: a param file takes no other attribute and no children")
        if has_name and ("value" in el.attrib) == bool(len(el)):
            raise LaunchRuleError(f"{where}: either a value attribute or nested params are needed")
    for value in el.attrib.values():
        check_substitutions(value, where)
    for child in el:
        check_element(child, el.tag, where)


def check_launch_file(path: Path) -> None:
    """Raises LaunchRuleError where `ros2 launch` jazzy would refuse the file (or ignore part of it)."""
    root = ET.parse(path).getroot()
    if root.tag != "launch":
        raise LaunchRuleError(f"{path}: Expected 'launch' as root tag")
    unread = sorted(set(root.attrib) - RULES["launch"].attributes)
    if unread:
        raise LaunchRuleError(f"{path}:<launch>: attribute(s) {unread} are not read")
    for child in root:
        check_element(child, "launch", path.name)


def elements_in(path: Path) -> List[str]:
    return sorted({el.tag for el in ET.parse(path).getroot().iter()})
