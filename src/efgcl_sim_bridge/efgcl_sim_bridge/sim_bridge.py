"""ROS 2 node: the MuJoCo KLEIYN (the students' own model and physics) behind the driver topic contract.

    ros2 run efgcl_sim_bridge sim_bridge --ros-args -p real_time_factor:=1.0
    ros2 run efgcl_sim_bridge sim_bridge --ros-args -p lockstep:=true

The node is efgcl_driver_shell's shell (driver_node.py: topics, lockstep, reset, parameters) with the MuJoCo
engine (simulator.py); efgcl_bullet_driver is the same shell on PyBullet.
"""

from __future__ import annotations

from efgcl_driver_shell.driver_node import run_driver

from .simulator import Simulator


def main(argv=None) -> int:
    return run_driver(Simulator, "efgcl_sim_bridge", "sim_bridge", argv)


if __name__ == "__main__":
    raise SystemExit(main())
