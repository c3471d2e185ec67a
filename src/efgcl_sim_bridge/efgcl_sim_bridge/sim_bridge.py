"""ROS 2 node: the MuJoCo KLEIYN (the students' own model and physics) behind the driver topic contract.

    ros2 run efgcl_sim_bridge sim_bridge --ros-args -p real_time_factor:=1.0
    ros2 run efgcl_sim_bridge sim_bridge --ros-args -p lockstep:=true

The node is efgcl_sim_driver's shell (driver_node.py: topics, lockstep, reset, parameters) with the MuJoCo
engine (simulator.py); efgcl_bullet_driver is the same shell on PyBullet.
"""

from __future__ import annotations

from efgcl_sim_driver.driver_node import run_driver

from efgcl_interface.command import DEFAULT_DRIVER_NODE

from .simulator import Simulator


def main(argv=None) -> int:
    return run_driver(Simulator, DEFAULT_DRIVER_NODE, "efgcl_sim_bridge", argv)


if __name__ == "__main__":
    raise SystemExit(main())
