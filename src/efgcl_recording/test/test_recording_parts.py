"""efgcl_recording's pure parts, without DDS: the topic filter, the QoS metadata rosbag2 reads, a bag's files,
and stripping a recording of /sim/* (what a real robot's recording holds). The recorder, replay and repair
through DDS and against rosbag2's rules are in efgcl_system_tests (test_recorder, test_mcap, test_faults)."""

import pytest

from efgcl_recording.bag_writer import TopicFilter
from efgcl_recording.mcap_io import bag_files, parse_qos_metadata, qos_dict, qos_metadata, without_sim


def test_the_topic_filter_stays_in_its_namespace_and_applies_include_then_exclude():
    robot1 = TopicFilter(namespace="/robot1", include="joint|imu", exclude="^/robot1/sim/")
    assert robot1("/robot1/joint_states") and robot1("/robot1/imu/data")
    assert not robot1("/robot2/joint_states")  # another robot's namespace
    assert not robot1("/robot1/odom")  # not included
    assert not robot1("/robot1/sim/joint_truth")  # excluded though it matches "joint"
    named = TopicFilter(topics=["/joint_states"])
    assert named("/joint_states") and not named("/imu/data")
    with pytest.raises(ValueError, match="bad topic regular expression"):
        TopicFilter(include="[ji")


def test_qos_metadata_round_trips_and_reads_the_integer_form_of_older_bags():
    profiles = [qos_dict(depth=100, durability="transient_local"), qos_dict(reliability="best_effort")]
    assert parse_qos_metadata(qos_metadata(profiles)) == profiles
    assert qos_metadata([]) == ""
    legacy = "- history: 1\n  depth: 10\n  reliability: 2\n  durability: 1\n  liveliness: 1\n"
    (old,) = parse_qos_metadata(legacy)  # metadata version <= 8: rmw's enums as integers
    assert (old["history"], old["reliability"], old["durability"]) == ("keep_last", "best_effort", "transient_local")
    with pytest.raises(ValueError, match="not a YAML sequence"):
        parse_qos_metadata("depth: 10")


def test_a_bag_is_a_file_or_a_rosbag2_folder_in_its_metadatas_order(tmp_path):
    single = tmp_path / "run.mcap"
    assert bag_files(str(single)) == [single]
    folder = tmp_path / "split"
    folder.mkdir()
    (folder / "metadata.yaml").write_text(
        "rosbag2_bagfile_information:\n  relative_file_paths: [split_1.mcap, split_0.mcap]\n"
    )
    assert bag_files(str(folder)) == [folder / "split_1.mcap", folder / "split_0.mcap"]
    (tmp_path / "empty").mkdir()
    with pytest.raises(ValueError, match="without a rosbag2 metadata.yaml"):
        bag_files(str(tmp_path / "empty"))


def test_what_a_real_robot_records_is_everything_but_the_simulators_topics():
    assert without_sim("/joint_states") and without_sim("/robot1/imu/data") and without_sim("/odom")
    assert not without_sim("/sim/ground_truth") and not without_sim("/robot1/sim/com")
