"""The workstation's tools around a robot's graph: the demo and the transfer campaign (which start the graph
as sim.launch.xml describes it, with the pip-only launch reader), the analysis and comparison of recordings,
and the driver conformance check. Nothing here runs on the robot (efgcl_policy_node is that side)."""
