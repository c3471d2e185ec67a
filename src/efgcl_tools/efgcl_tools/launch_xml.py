"""Read a ROS 2 XML launch file into the processes it describes, for machines without `ros2 launch`.

`ros2 launch` (the `launch` / `launch_ros` packages) is not on the package registries, so the pip-only
`demo` and `campaign` start the graph that the launch file describes, read from the file itself: one
description of the graph, whichever way it is started. What this reader accepts it reads as launch and
launch_ros (jazzy) do; anything else is refused with one line naming the element or attribute, never
skipped in silence (src/efgcl_system_tests/test/launch_rules.py holds the accepted set to what launch_ros jazzy parses):

    <launch>
    <arg name [default] [description] [if|unless]> [<choice value/>...]
    <group [scoped] [forwarding] [if|unless]>   scoped (default true): args and namespaces pushed inside end
                                                 with it; forwarding="false": the group starts with no args
    <push-ros-namespace namespace [if|unless]/>  relative: appended to the pushed one; absolute: replaces it
    <node pkg exec [name] [namespace] [output] [launch-prefix] [if|unless]>
        <param name value/> | <param from/>      in document order (a later one wins, as in launch_ros)
        <remap from to/>
    substitutions $(var NAME), $(find-pkg-share PKG), $(equals A B), $(if COND THEN [ELSE]) (nested, unquoted);
    conditions true/1/false/0 (stripped, any case)

`launch-prefix` is split as a shell would (shlex). `output` is accepted and left to the caller (the demo
writes each node's output to a log file).
"""

from __future__ import annotations

import math
import re
import shlex
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Optional, Tuple


class LaunchFileError(ValueError):
    """The launch file cannot be read; the message says why."""


# what this reader accepts, per element: (attributes, child elements). A subset of what launch_ros jazzy
# reads for the same element (src/efgcl_system_tests/test/launch_rules.py).
ACCEPTED = {
    "launch": (set(), {"arg", "group", "push-ros-namespace", "push_ros_namespace", "node"}),
    "arg": ({"name", "default", "description", "if", "unless"}, {"choice"}),
    "choice": ({"value"}, set()),
    "group": (
        {"scoped", "forwarding", "if", "unless"},
        {"arg", "group", "push-ros-namespace", "push_ros_namespace", "node"},
    ),
    "push-ros-namespace": ({"namespace", "if", "unless"}, set()),
    "push_ros_namespace": ({"namespace", "if", "unless"}, set()),
    "node": ({"pkg", "exec", "name", "namespace", "output", "launch-prefix", "if", "unless"}, {"param", "remap"}),
    "param": ({"name", "value", "from"}, set()),
    "remap": ({"from", "to"}, set()),
}
REQUIRED = {
    "arg": ("name",),
    "choice": ("value",),
    "push-ros-namespace": ("namespace",),
    "push_ros_namespace": ("namespace",),
    "node": ("pkg", "exec"),
    "remap": ("from", "to"),
}
_TOKEN = r"[A-Za-z_][A-Za-z0-9_]*"
_NAMESPACE = re.compile(rf"^/$|^(/{_TOKEN})+$")  # rmw's validate_namespace, for what this reader makes


@dataclass
class NodeSpec:
    package: str
    executable: str
    name: Optional[str] = None  # None: the node keeps the name its executable gives it (no __node remap)
    namespace: Optional[str] = None  # absolute, or None: no __ns remap
    parameters: List[Tuple[str, ...]] = field(default_factory=list)  # ("file", path) | ("value", name, value)
    remaps: List[Tuple[str, str]] = field(default_factory=list)
    prefix: List[str] = field(default_factory=list)  # launch-prefix, split like a shell would

    @property
    def label(self) -> str:
        """What to call the process (its node name, else its executable)."""
        return self.name or self.executable

    @property
    def param_files(self) -> List[str]:
        return [p[1] for p in self.parameters if p[0] == "file"]

    @property
    def params(self) -> List[Tuple[str, str]]:
        return [(p[1], p[2]) for p in self.parameters if p[0] == "value"]

    def ros_args(self, extra_params: Optional[Dict[str, str]] = None) -> List[str]:
        """The ROS arguments `ros2 launch` gives this node: parameters in document order (rcl applies
        --params-file and -p in the order given, so a later one wins), then ``extra_params``."""
        args = ["--ros-args"]
        if self.name is not None:
            args += ["-r", f"__node:={self.name}"]
        if self.namespace is not None:
            args += ["-r", f"__ns:={self.namespace}"]
        for p in self.parameters:
            args += ["--params-file", p[1]] if p[0] == "file" else ["-p", f"{p[1]}:={p[2]}"]
        for key, value in (extra_params or {}).items():
            args += ["-p", f"{key}:={value}"]
        for src, dst in self.remaps:
            args += ["-r", f"{src}:={dst}"]
        return args


def _is_bool(text: str) -> bool:
    return text.lower() in ("true", "false", "1", "0")


def _as_bool(text: str, where: str, what: str) -> bool:
    if not _is_bool(text.strip()):
        raise LaunchFileError(f"{where}: {what} {text!r} is not one of true, false, 1, 0")
    return text.strip().lower() in ("true", "1")


def _equals(left: str, right: str) -> str:
    """launch's EqualsSubstitution: booleans as booleans, numbers within float closeness, else the text."""
    if _is_bool(left) and _is_bool(right):
        return str((left.lower() in ("true", "1")) == (right.lower() in ("true", "1"))).lower()
    try:
        return str(math.isclose(float(left), float(right))).lower()
    except ValueError:
        return str(left == right).lower()


def _split_arguments(text: str, where: str) -> List[str]:
    """A substitution's arguments: split at whitespace outside nested $( ) (quotes are not read here)."""
    if "'" in text or '"' in text:
        raise LaunchFileError(f"{where}: quoted substitution arguments are not supported by this reader")
    args, depth, current = [], 0, ""
    for ch in text:
        if ch.isspace() and depth == 0:
            if current:
                args.append(current)
            current = ""
            continue
        depth += ch == "("
        depth -= ch == ")"
        current += ch
    if current:
        args.append(current)
    return args


def _one_substitution(name: str, raw_args: str, configs: Dict[str, str], where: str) -> str:
    args = [_substitute(a, configs, where) for a in _split_arguments(raw_args, where)]
    if name == "var" and len(args) == 1:
        if args[0] not in configs:
            raise LaunchFileError(f"{where}: $(var {args[0]}): launch configuration {args[0]!r} does not exist here")
        return configs[args[0]]
    if name == "find-pkg-share" and len(args) == 1:
        from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

        try:
            return get_package_share_directory(args[0])
        except PackageNotFoundError:
            raise LaunchFileError(
                f"{where}: $(find-pkg-share {args[0]}): package {args[0]!r} is not in the ament index"
            ) from None
    if name == "equals" and len(args) == 2:
        return _equals(*args)
    if name == "if" and len(args) in (2, 3):
        return args[1] if _as_bool(args[0], where, "$(if) condition") else (args[2] if len(args) == 3 else "")
    raise LaunchFileError(f"{where}: substitution $({name} {raw_args}) is not supported by this reader")


def _substitute(text: str, configs: Dict[str, str], where: str) -> str:
    """Perform the substitutions of an attribute's text, nested ones first, as launch's frontend does."""
    out, i = "", 0
    while True:
        start = text.find("$(", i)
        if start < 0:
            return out + text[i:]
        out += text[i:start]
        depth, j = 1, start + 2
        while j < len(text) and depth:
            depth += text[j] == "("
            depth -= text[j] == ")"
            j += 1
        if depth:
            raise LaunchFileError(f"{where}: unclosed substitution in {text!r}")
        body = text[start + 2 : j - 1]
        name, _, raw_args = body.strip().partition(" ")
        out += _one_substitution(name, raw_args.strip(), configs, where)
        i = j


def _prefix_namespace(base: Optional[str], ns: Optional[str]) -> Optional[str]:
    """launch_ros.utilities.prefix_namespace, then make_namespace_absolute."""
    if base is None and ns is None:
        return None
    if ns is None:
        combined = base
    elif not base or ns.startswith("/"):
        combined = ns
    else:
        combined = ("" if base == "/" else base) + "/" + ns
    if combined != "/":
        combined = combined.rstrip("/")
    return combined if combined.startswith("/") else "/" + combined


class _Reader:
    def __init__(self, path: Path, overrides: Dict[str, str]):
        self.path = path
        self.overrides = overrides
        self.declared = set()
        self.nodes: List[NodeSpec] = []

    def where(self, el) -> str:
        return f"{self.path.name}:<{el.tag}>"

    def check(self, el, parent_tag: str) -> Dict[str, str]:
        """The element's attributes, after refusing what this reader does not read."""
        where = self.where(el)
        if el.tag not in ACCEPTED or el.tag not in ACCEPTED[parent_tag][1]:
            raise LaunchFileError(f"{where}: element <{el.tag}> inside <{parent_tag}> is not supported by this reader")
        attrs, _ = ACCEPTED[el.tag]
        unknown = sorted(set(el.attrib) - attrs)
        if unknown:
            raise LaunchFileError(
                f"{where}: attribute(s) {unknown} not supported by this reader; it reads {sorted(attrs)}"
            )
        missing = [a for a in REQUIRED.get(el.tag, ()) if a not in el.attrib]
        if missing:
            raise LaunchFileError(f"{where}: required attribute(s) {missing} missing")
        if "if" in el.attrib and "unless" in el.attrib:
            raise LaunchFileError(f"{where}: if and unless conditions can't be used simultaneously")
        return el.attrib

    def condition(self, el, configs) -> bool:
        for attr, want in (("if", True), ("unless", False)):
            if attr in el.attrib:
                value = _substitute(el.attrib[attr], configs, self.where(el)).strip().lower()
                if value not in ("true", "false", "1", "0"):
                    raise LaunchFileError(
                        f"{self.where(el)}: condition {attr}={value!r} is not one of true, false, 1, 0"
                    )
                if (value in ("true", "1")) != want:
                    return False
        return True

    @staticmethod
    def boolean(el, attr: str, default: bool, where: str) -> bool:
        if attr not in el.attrib:
            return default
        value = el.attrib[attr].strip().lower()
        if value not in ("true", "false"):
            raise LaunchFileError(f"{where}: {attr}={el.attrib[attr]!r} is not true or false")
        return value == "true"

    def walk(self, el, configs: Dict[str, str], namespace: Optional[str]) -> Optional[str]:
        """Run the children of ``el`` in order; ``configs`` is changed in place. Returns the namespace."""
        for child in el:
            self.check(child, el.tag)
            where = self.where(child)
            if not self.condition(child, configs):
                continue
            if child.tag == "arg":
                self.arg(child, configs)
            elif child.tag == "group":
                if self.boolean(child, "scoped", True, where):
                    inner = dict(configs) if self.boolean(child, "forwarding", True, where) else {}
                    self.walk(child, inner, namespace)  # args and the pushed namespace end with the group
                else:
                    namespace = self.walk(child, configs, namespace)
            elif child.tag in ("push-ros-namespace", "push_ros_namespace"):
                namespace = _prefix_namespace(namespace, _substitute(child.attrib["namespace"], configs, where))
                self.valid_namespace(namespace, where)
            elif child.tag == "node":
                self.node(child, configs, namespace)
        return namespace

    def valid_namespace(self, ns: Optional[str], where: str) -> None:
        if ns is not None and not _NAMESPACE.match(ns):
            raise LaunchFileError(f"{where}: the resulting namespace {ns!r} is invalid")

    def arg(self, el, configs) -> None:
        where = self.where(el)
        name = el.attrib["name"]
        self.declared.add(name)
        choices = [self.check(c, "arg")["value"] for c in el]
        if name not in configs:  # given on the command line (or set before): the default is not used
            if "default" not in el.attrib:
                raise LaunchFileError(f"{where}: required launch argument {name!r} was not provided")
            configs[name] = _substitute(el.attrib["default"], configs, where)
        if choices and configs[name] not in choices:
            raise LaunchFileError(f"{where}: argument {name!r} value {configs[name]!r} is not one of {choices}")

    def node(self, el, configs, namespace) -> None:
        where = self.where(el)
        a = {k: _substitute(v, configs, where) for k, v in el.attrib.items() if k not in ("if", "unless")}
        ns = _prefix_namespace(namespace, a.get("namespace"))
        self.valid_namespace(ns, where)
        spec = NodeSpec(a["pkg"], a["exec"], a.get("name"), ns, prefix=shlex.split(a.get("launch-prefix", "")))
        for sub in el:
            self.check(sub, "node")
            sw = f"{where}<{sub.tag}>"
            s = {k: _substitute(v, configs, sw) for k, v in sub.attrib.items()}
            if sub.tag == "remap":
                spec.remaps.append((s["from"], s["to"]))
            elif "from" in s and "name" in s:
                raise LaunchFileError(f"{sw}: name and from attributes are mutually exclusive")
            elif "from" in s:
                if "value" in s:
                    raise LaunchFileError(f"{sw}: a parameter file takes no value")
                spec.parameters.append(("file", s["from"]))
            elif "name" in s and "value" in s:
                spec.parameters.append(("value", s["name"], s["value"]))
            else:
                raise LaunchFileError(f"{sw}: a parameter needs name and value, or from")
        self.nodes.append(spec)


def read_launch(path: str, overrides: Optional[Dict[str, str]] = None) -> List[NodeSpec]:
    """The nodes a launch file starts with these argument values (``overrides``: name -> value)."""
    p = Path(path)
    try:
        root = ET.parse(p).getroot()
    except (OSError, ET.ParseError) as exc:
        raise LaunchFileError(f"{p}: {exc}") from None
    if root.tag != "launch":
        raise LaunchFileError(f"{p}: the root element is <{root.tag}>, not <launch>")
    if root.attrib:
        raise LaunchFileError(f"{p.name}:<launch>: attribute(s) {sorted(root.attrib)} not supported by this reader")
    reader = _Reader(p, {k: str(v) for k, v in (overrides or {}).items()})
    # launch arguments given on the command line are launch configurations from the start
    reader.walk(root, dict(reader.overrides), None)
    unknown = sorted(set(reader.overrides) - reader.declared)
    if unknown:
        raise LaunchFileError(f"{p}: unknown launch arguments {unknown}; declared: {sorted(reader.declared)}")
    return reader.nodes


def bringup_launch_file(name: str) -> Path:
    """An installed launch file of efgcl_bringup, found through the ament index."""
    from ament_index_python.packages import get_package_share_directory

    return Path(get_package_share_directory("efgcl_bringup")) / "launch" / name
