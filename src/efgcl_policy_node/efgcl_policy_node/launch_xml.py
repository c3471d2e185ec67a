"""Read a ROS 2 XML launch file into the processes it describes, for machines without `ros2 launch`.

`ros2 launch` (the `launch` / `launch_ros` packages) is not on the package registries, so the pip-only
`demo` and `campaign` start the graph that the launch file describes, read from the file itself: one
description of the graph, whichever way it is started. The subset read here is what this workspace's
launch files use, and anything else is refused with the element's name, never skipped in silence:

    <launch> <arg name default/> <group> <push-ros-namespace namespace/>
    <node pkg exec name namespace output launch-prefix if unless> <param name value/> <param from/> <remap from to/>
    substitutions $(var NAME) and $(find-pkg-share PKG); conditions "true" / "false" (after substitution)
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Optional, Tuple


class LaunchFileError(ValueError):
    """The launch file cannot be read; the message says why."""


@dataclass
class NodeSpec:
    package: str
    executable: str
    name: str
    namespace: str = ""
    param_files: List[str] = field(default_factory=list)
    params: List[Tuple[str, str]] = field(default_factory=list)
    remaps: List[Tuple[str, str]] = field(default_factory=list)
    prefix: List[str] = field(default_factory=list)  # launch-prefix, split like a shell would (no quoting)

    def ros_args(self, extra_params: Optional[Dict[str, str]] = None) -> List[str]:
        """The command-line arguments `ros2 launch` gives this node (parameters in file order, then values)."""
        args = ["--ros-args", "-r", f"__node:={self.name}"]
        if self.namespace:
            args += ["-r", f"__ns:={self.namespace}"]
        for src, dst in self.remaps:
            args += ["-r", f"{src}:={dst}"]
        for f in self.param_files:
            args += ["--params-file", f]
        for key, value in list(self.params) + list((extra_params or {}).items()):
            args += ["-p", f"{key}:={value}"]
        return args


_SUB = re.compile(r"\$\((var|find-pkg-share) ([A-Za-z0-9_]+)\)")


def _substitute(text: str, args: Dict[str, str], where: str) -> str:
    def one(m):
        kind, name = m.groups()
        if kind == "var":
            if name not in args:
                raise LaunchFileError(f"{where}: $(var {name}) is not a declared argument")
            return args[name]
        from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

        try:
            return get_package_share_directory(name)
        except PackageNotFoundError:
            raise LaunchFileError(f"{where}: package {name!r} is not in the ament index") from None

    out = _SUB.sub(one, text)
    if "$(" in out:
        raise LaunchFileError(f"{where}: unsupported substitution in {text!r}")
    return out


def _condition(el, args, where) -> bool:
    for attr, want in (("if", True), ("unless", False)):
        if attr in el.attrib:
            value = _substitute(el.attrib[attr], args, where).strip().lower()
            if value not in ("true", "false", "1", "0"):
                raise LaunchFileError(f"{where}: condition {attr}={value!r} is not true/false")
            if (value in ("true", "1")) != want:
                return False
    return True


def read_launch(path: str, overrides: Optional[Dict[str, str]] = None) -> List[NodeSpec]:
    """The nodes a launch file starts with these argument values (``overrides``: name -> value)."""
    p = Path(path)
    try:
        root = ET.parse(p).getroot()
    except (OSError, ET.ParseError) as exc:
        raise LaunchFileError(f"{p}: {exc}") from None
    if root.tag != "launch":
        raise LaunchFileError(f"{p}: the root element is <{root.tag}>, not <launch>")
    overrides = {k: str(v) for k, v in (overrides or {}).items()}
    args: Dict[str, str] = {}
    declared = set()
    nodes: List[NodeSpec] = []

    def walk(el, namespace: str) -> None:
        for child in el:
            where = f"{p.name}:<{child.tag}>"
            if child.tag == "arg":
                name = child.attrib["name"]
                declared.add(name)
                if name in overrides:
                    args[name] = overrides[name]
                elif "default" in child.attrib:
                    args[name] = _substitute(child.attrib["default"], args, where)
                else:
                    raise LaunchFileError(f"{where}: argument {name!r} has no default and was not given")
            elif child.tag == "group":
                if _condition(child, args, where):
                    walk(child, namespace)
            elif child.tag in ("push-ros-namespace", "push_ros_namespace"):
                ns = _substitute(child.attrib.get("namespace", ""), args, where).strip("/")
                if ns:
                    namespace = f"{namespace.rstrip('/')}/{ns}" if namespace else f"/{ns}"
            elif child.tag == "node":
                if not _condition(child, args, where):
                    continue
                a = {k: _substitute(v, args, where) for k, v in child.attrib.items() if k not in ("if", "unless")}
                ns = namespace
                if a.get("namespace"):
                    ns = f"{ns.rstrip('/')}/{a['namespace'].strip('/')}" if ns else f"/{a['namespace'].strip('/')}"
                spec = NodeSpec(
                    a["pkg"], a["exec"], a.get("name", a["exec"]), ns, prefix=a.get("launch-prefix", "").split()
                )
                for sub in child:
                    sw = f"{where}<{sub.tag}>"
                    if not _condition(sub, args, sw):
                        continue
                    s = {k: _substitute(v, args, sw) for k, v in sub.attrib.items() if k not in ("if", "unless")}
                    if sub.tag == "param" and "from" in s:
                        spec.param_files.append(s["from"])
                    elif sub.tag == "param":
                        spec.params.append((s["name"], s["value"]))
                    elif sub.tag == "remap":
                        spec.remaps.append((s["from"], s["to"]))
                    else:
                        raise LaunchFileError(f"{sw}: not supported by this reader")
                nodes.append(spec)
            else:
                raise LaunchFileError(f"{where}: not supported by this reader")

    walk(root, "")
    unknown = sorted(set(overrides) - declared)
    if unknown:
        raise LaunchFileError(f"{p}: unknown launch arguments {unknown}; declared: {sorted(declared)}")
    return nodes


def bringup_launch_file(name: str) -> Path:
    """An installed launch file of efgcl_bringup, found through the ament index."""
    from ament_index_python.packages import get_package_share_directory

    return Path(get_package_share_directory("efgcl_bringup")) / "launch" / name
