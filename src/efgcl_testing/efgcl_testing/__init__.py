"""Test support for the workspace's tests and benchmarks, not product code (as launch_testing is ROS 2's): real
executables started as processes over DDS, a test-side node, the demo run by the benchmarks (ros_harness)."""
