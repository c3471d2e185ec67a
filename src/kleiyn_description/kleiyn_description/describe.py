"""Print KLEIYN's joint table (policy order, limits, gains, default pose)."""

from __future__ import annotations

import argparse
import json

from . import robot, spec


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--json", action="store_true", help="print the interface as JSON")
    args = parser.parse_args(argv)
    if args.json:
        print(json.dumps(robot.description(), indent=2))
        return 0
    print(f"{robot.ROBOT_NAME}: {robot.NUM_JOINTS} joints, {robot.TOTAL_MASS} kg, MJCF {robot.mjcf_path()}")
    print(f"{'#':>2} {'joint':<18} {'lower':>6} {'upper':>6} {'default':>7} {'tau_max':>7} {'kp':>5} {'kd':>5}")
    for i, j in enumerate(spec.JOINTS):
        print(
            f"{i:>2} {j.name:<18} {j.range[0]:>6.2f} {j.range[1]:>6.2f} {j.default:>7.2f} "
            f"{j.torque_limit:>7.1f} {j.kp:>5.1f} {j.kd:>5.2f}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
