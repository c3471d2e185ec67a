"""A gap file names the simulated driver by its node name (DEFAULT_DRIVER_NODE); one written before the node was
renamed (2026-12-25), keyed by its former name, reads the same."""

import pytest

from efgcl_interface.command import DEFAULT_DRIVER_NODE, FORMER_DRIVER_NODES
from efgcl_interface.gaps import GapError, load_gap_file


def test_a_gap_file_keyed_by_the_drivers_former_name_reads_as_one_keyed_by_its_name(tmp_path):
    body = "  mass_scale: [0.9, 1.1]\n  command_latency: 0.01\nbeyond_training: [command_latency]\n"
    now = tmp_path / "now.yaml"
    now.write_text(f"{DEFAULT_DRIVER_NODE}:\n{body}")
    assert DEFAULT_DRIVER_NODE not in FORMER_DRIVER_NODES
    expected = ({"mass_scale": [0.9, 1.1], "command_latency": 0.01}, ["command_latency"])
    assert load_gap_file(str(now)) == expected
    for former in FORMER_DRIVER_NODES:  # sim_bridge (MuJoCo), bullet_driver (PyBullet)
        before = tmp_path / f"{former}.yaml"
        before.write_text(f"{former}:\n{body}")
        assert load_gap_file(str(before)) == expected


def test_a_gap_file_naming_the_driver_twice_or_not_at_all_is_refused(tmp_path):
    both = tmp_path / "both.yaml"
    both.write_text(f"{DEFAULT_DRIVER_NODE}:\n  mass_scale: 1.0\n{FORMER_DRIVER_NODES[0]}:\n  mass_scale: 1.1\n")
    with pytest.raises(GapError, match="name the driver"):
        load_gap_file(str(both))
    neither = tmp_path / "neither.yaml"
    neither.write_text("beyond_training: []\n")
    with pytest.raises(GapError, match=f"needs a '{DEFAULT_DRIVER_NODE}:' mapping"):
        load_gap_file(str(neither))
