"""ROS 2 node: the PyBullet KLEIYN (from the URDF alone) behind the driver topic contract.

    ros2 run efgcl_bullet_driver bullet_driver --ros-args -p lockstep:=true -p pd_rate_hz:=500.0

The node is efgcl_driver_shell's shell (driver_node.py: topics, lockstep, reset, parameters) with the
PyBullet engine (bullet_engine.py); it imports nothing of efgcl_sim_bridge. sim.launch.xml starts it with
driver:=bullet (named driver there, as the simulated robot's driver is, whatever its engine).
"""

from __future__ import annotations

from efgcl_driver_shell.driver_node import run_driver

from .bullet_engine import BulletEngine


def main(argv=None) -> int:
    return run_driver(BulletEngine, "efgcl_bullet_driver", "bullet_driver", argv)


if __name__ == "__main__":
    raise SystemExit(main())
