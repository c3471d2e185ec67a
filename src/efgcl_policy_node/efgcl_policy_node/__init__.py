"""EFGCL policy node: policy interface, artifact loader, controller and ROS nodes."""
