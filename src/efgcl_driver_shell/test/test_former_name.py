"""The simulated drivers' node was named sim_bridge (MuJoCo) or bullet_driver (PyBullet) until 2026-12-25. rcl applies a parameter file's section only
to the node its key names, so a file keyed by the former name would be skipped without a word: the driver reads
it as its own (params_files_renamed), keeping the arguments' order and so which value wins."""

import yaml
from efgcl_driver_shell.driver_node import node_name_in, params_files_renamed

from efgcl_interface.command import DEFAULT_DRIVER_NODE


def test_a_params_file_keyed_by_the_former_name_is_read_as_the_drivers_own(tmp_path):
    old = tmp_path / "old.yaml"
    old.write_text(
        "/**/sim_bridge:\n  ros__parameters: {mass_scale: 1.05}\n"
        "sim_bridge:\n  ros__parameters: {seed: 3}\n"
        "/robot1/bullet_driver:\n  ros__parameters: {motor_strength: 0.9}\n"
        "policy_node:\n  ros__parameters: {command: 0.2}\n"
    )
    new = tmp_path / "new.yaml"
    new.write_text(f"/**/{DEFAULT_DRIVER_NODE}:\n  ros__parameters: {{mass_scale: 1.0}}\n")
    args = ["sim_bridge", "--ros-args", "--params-file", str(old), "-p", "lockstep:=true", "--params-file", str(new)]
    (tmp_path / "copies").mkdir()
    out, notes = params_files_renamed(args, DEFAULT_DRIVER_NODE, str(tmp_path / "copies"))
    assert len(notes) == 1 and str(old) in notes[0] and "former name 'sim_bridge' and 'bullet_driver'" in notes[0]
    # the new file is untouched and stays after the old one: its value still wins, as rcl reads them in order
    assert out[:3] == args[:3] and out[4:] == args[4:] and out[3] != str(old)
    copy = yaml.safe_load(open(out[3]))
    assert copy == {
        f"/**/{DEFAULT_DRIVER_NODE}": {"ros__parameters": {"mass_scale": 1.05}},
        DEFAULT_DRIVER_NODE: {"ros__parameters": {"seed": 3}},
        f"/robot1/{DEFAULT_DRIVER_NODE}": {"ros__parameters": {"motor_strength": 0.9}},
        "policy_node": {"ros__parameters": {"command": 0.2}},
    }


def test_outside_the_ros_arguments_or_under_the_former_name_nothing_is_renamed(tmp_path):
    old = tmp_path / "old.yaml"
    old.write_text("/**/sim_bridge:\n  ros__parameters: {mass_scale: 1.05}\n")
    # a program argument that happens to follow "--params-file" before --ros-args is not rcl's
    args = ["x", "--params-file", str(old)]
    assert params_files_renamed(args, DEFAULT_DRIVER_NODE, str(tmp_path)) == (args, [])
    # a node remapped to the former name reads the file as rcl does
    remapped = ["x", "--ros-args", "-r", "__node:=sim_bridge", "--params-file", str(old)]
    name = node_name_in(remapped, DEFAULT_DRIVER_NODE)
    assert name == "sim_bridge"
    assert params_files_renamed(remapped, name, str(tmp_path)) == (remapped, [])
    # a file rcl cannot read is left to rcl's own refusal
    broken = ["x", "--ros-args", "--params-file", str(tmp_path / "missing.yaml")]
    assert params_files_renamed(broken, DEFAULT_DRIVER_NODE, str(tmp_path)) == (broken, [])
