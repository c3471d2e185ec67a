"""The EFGCL policy contract (numpy only): what training, the nodes and the analysis must agree on.

- ``policy``: observation layout and map, action-to-target map, the artifact's metadata schema
- ``success``: the task success tests that the artifact carries
- ``timebase``: integer-nanosecond time and ROS stamps, both directions
- ``topics``: topic and service names and their QoS, as plain data
"""
