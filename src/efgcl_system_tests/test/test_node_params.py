"""The nodes' parameter schemas (efgcl_interface.node_params): the files generated from them are current, the
files and launch files name only parameters the schemas have, and the controller's defaults are the schema's."""

import dataclasses
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import yaml

from efgcl_interface.node_params import DRIVER_NODE, POLICY_NODE, SCHEMAS, generated_texts
from efgcl_policy_node.controller import ControllerConfig

ROOT = Path(__file__).resolve().parents[3]


@pytest.mark.parametrize("path", list(generated_texts(lambda p: (ROOT / p).read_text())))
def test_a_generated_file_is_current(path):
    want = generated_texts(lambda p: (ROOT / p).read_text())[path]
    assert (ROOT / path).read_text() == want, f"{path} is not current: run scripts/generate_params.py"


def test_the_parameter_files_load_as_ros_parameter_files_with_the_schema_types():
    for name, schema in (("policy_node", POLICY_NODE), ("driver", DRIVER_NODE)):
        data = yaml.safe_load((ROOT / "config" / "nodes" / f"{name}.yaml").read_text())
        params = data[f"/**/{schema.node}"]["ros__parameters"]
        assert params, name
        for key, value in params.items():
            default = schema[key].default
            assert type(value) is type(default) and value == default, (key, value, default)
    # the other parameter files set only parameters the schemas have, of their types
    for other, schema in (("driver_gap.yaml", DRIVER_NODE), ("joy_mapping.yaml", POLICY_NODE)):
        data = yaml.safe_load((ROOT / "config" / "nodes" / other).read_text())
        for key, value in next(iter(data.values()))["ros__parameters"].items():
            assert type(value) is type(schema[key].default), (other, key, value)


def test_the_launch_files_set_only_parameters_the_schemas_have():
    nodes = {schema.node: schema for schema in SCHEMAS}
    seen = 0
    for launch in sorted((ROOT / "src" / "efgcl_bringup" / "launch").glob("*.launch.xml")):
        for node in ET.parse(launch).getroot().iter("node"):
            schema = nodes.get(node.get("name"))
            if schema is None:
                continue
            for param in node.iter("param"):
                if param.get("name"):
                    assert param.get("name") in schema.params, (launch.name, node.get("name"), param.get("name"))
                    seen += 1
    assert seen >= 20, seen  # the launch files' parameters of the two nodes


def test_the_controller_defaults_are_the_policy_node_schema():
    for f in dataclasses.fields(ControllerConfig):
        if f.name in POLICY_NODE.params and f.name != "command":
            assert f.default == POLICY_NODE.default(f.name), f.name


def test_every_schema_states_a_description_and_a_unit_where_its_name_says_seconds_or_hz():
    for schema in SCHEMAS:
        for p in schema:
            assert p.description, (schema.node, p.name)
            if re.search(r"(_rate|_timeout|_duration)$", p.name) and p.name != "sensor_timeout_periods":
                assert p.unit in ("s", "Hz"), (schema.node, p.name, p.unit)


def test_a_schema_refuses_a_parameter_declared_twice_and_an_unknown_default():
    from efgcl_interface.node_params import NodeSchema, Param

    with pytest.raises(ValueError, match="declared twice"):
        NodeSchema("n", [Param("a", 1, "x"), Param("a", 2, "y")], "")
    with pytest.raises(KeyError, match="no parameter"):
        POLICY_NODE.declare_all(object(), defaults={"nonexistent": 1}, declare=lambda *a, **k: None)
