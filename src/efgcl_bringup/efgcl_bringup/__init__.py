"""Bringup of the EFGCL graph: launch files, and the node parameter files, gap files and students they install."""
