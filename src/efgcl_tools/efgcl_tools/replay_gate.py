"""The replay gate: before the next real trial, play a recording's commands through both simulated drivers with
the identified parameters and check that they reproduce it.

    ros2 run efgcl_tools replay_gate BAG... --identified DIR/identified.json [--engines mujoco,bullet]
        [--max-rmse 0.015] [--out gate.json]

For each recording and engine (efgcl_tools.identify_replay: the robot-side topics only, the replay from the
recorded start, compared over the window identify fits): the per-joint position RMSE, the share of samples whose
torque sits at a limit in the replay and in the recording's effort, and the recording's timing (command and
sensor periods against the student's control period). PASS when, on every engine,

- the mean joint RMSE is <= --max-rmse (default 0.015 rad: three times the 0.005 rad encoder noise of
  config/campaign/default.yaml; a replay of the true model measured 0.005-0.006 rad, the nominal model 0.02-0.06
  rad on the identification draws);
- no joint's RMSE is above twice that;
- the shares of samples at the torque limit (within 2 %) differ by <= 0.05 (a motor that saturates on the robot and not in the model, or the other
  way round, is a strength or torque-speed error the RMSE can hide);
- no command gap is over two control periods and no sensor gap over 5 sensor periods (a timing fault of the
  driver or the recording, which no parameter explains).

An identified term an engine does not model (PyBullet has no rotor inertia) is left at that engine's own model and
named. Exit 0: PASS; 1: FAIL; 2: bad input.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Dict, List, Sequence

import numpy as np

from efgcl_interface.gaps import GAPS
from kleiyn_description import robot

from . import identify_replay as ir
from .engine_rollout import engine_class

MAX_RMSE = 0.015
MAX_SATURATION_DIFFERENCE = 0.05
ENGINES = ("mujoco", "bullet")


def _timing(rec: ir.Recording, control_dt: float) -> Dict:
    cmd = np.diff(rec.t_cmd_ns) * 1e-9 if len(rec.t_cmd_ns) > 1 else np.zeros(1)
    js = np.diff(rec.t_ns) * 1e-9
    sensor_dt = float(np.median(js))
    return {
        "command_period_median_s": float(np.median(cmd)),
        "command_gap_max_s": float(cmd.max()),
        "sensor_period_median_s": sensor_dt,
        "sensor_gap_max_s": float(js.max()),
        "ok": bool(cmd.max() <= 2 * control_dt + 1e-9 and js.max() <= 5 * sensor_dt + 1e-9),
    }


def saturated_share(effort: np.ndarray, motor_strength: float) -> float:
    """The share of joint samples whose torque is within 2 % of the (identified) torque limit."""
    return float(np.mean(np.abs(effort) >= 0.98 * robot.TORQUE_LIMITS * motor_strength))


def gate(recs: Sequence[ir.Recording], identified: Dict, engines: Sequence[str], max_rmse: float, kp, kd) -> Dict:
    values = dict(identified["fitted_values"])
    latency = float(values.pop("command_latency", 0.0))
    results: List[Dict] = []
    for rec in recs:
        n = ir.fit_window(rec)
        win = ir.window(rec, n)
        timing = _timing(rec, robot.CONTROL_DT)
        for engine in engines:
            supported = engine_class(engine).SUPPORTED_GAPS
            used = {k: v for k, v in values.items() if k in supported}
            rep = ir.window_replay(ir.replay(rec, ir.gap_of(used, latency), engine, kp, kd), rec, n)
            rmse = ir.joint_rmse(win, rep)
            strength = values.get("motor_strength", 1.0)
            sat_replay = saturated_share(rep.effort, strength)
            sat_rec = saturated_share(win.effort, strength) if win.effort is not None else None
            checks = {
                "mean_rmse": bool(rmse.mean() <= max_rmse),
                "max_rmse": bool(rmse.max() <= 2 * max_rmse),
                "saturation": sat_rec is None or abs(sat_replay - sat_rec) <= MAX_SATURATION_DIFFERENCE,
                "timing": timing["ok"],
            }
            results.append(
                {
                    "recording": rec.path,
                    "engine": engine,
                    "window_s": ir.ns_to_seconds(int(win.t_ns[-1] - win.t_ns[0])),
                    "joint_rmse_rad": dict(zip(robot.JOINT_NAMES, rmse.tolist())),
                    "mean_rmse_rad": float(rmse.mean()),
                    "saturated_share_replay": sat_replay,
                    "saturated_share_recorded": sat_rec,
                    "timing": timing,
                    "not_modelled": sorted(set(values) - set(used)),
                    "checks": checks,
                    "pass": all(checks.values()),
                }
            )
    return {"max_rmse_rad": max_rmse, "results": results, "pass": all(r["pass"] for r in results)}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="replay_gate", description=__doc__.splitlines()[0])
    parser.add_argument("bags", nargs="+", help="recordings (.mcap or a split bag's folder)")
    parser.add_argument("--identified", required=True, help="identify's identified.json")
    parser.add_argument("--engines", default=",".join(ENGINES), help="simulated drivers to replay on")
    parser.add_argument("--max-rmse", type=float, default=MAX_RMSE, help="rad: the mean joint RMSE a pass allows")
    parser.add_argument("--policy", default="", help="student artifact whose PD gains the driver ran")
    parser.add_argument("--out", default="", help="write the gate's figures here (.json)")
    parser.add_argument("--force", action="store_true", help="replace an existing --out")
    args = parser.parse_args(argv)
    from efgcl_interface.outputs import OutputRefused, check_output

    try:
        engines = [e.strip() for e in args.engines.split(",") if e.strip()]
        bad = [e for e in engines if e not in ENGINES]
        if bad or not engines:
            raise ValueError(f"--engines {args.engines!r}: choose from {', '.join(ENGINES)}")
        if not 0 < args.max_rmse < 1:
            raise ValueError(f"--max-rmse {args.max_rmse:g}: a joint RMSE in rad, in (0, 1)")
        path = Path(args.identified)
        if not path.is_file():
            raise ValueError(f"--identified {path} does not exist")
        try:
            identified = json.loads(path.read_text())
            values = identified["fitted_values"]
        except (json.JSONDecodeError, KeyError, TypeError):
            raise ValueError(f"--identified {path}: not an identify result (no fitted_values)") from None
        unknown = sorted(set(values) - set(GAPS))
        if unknown:
            raise ValueError(f"--identified {path}: {', '.join(unknown)} not in the gap vocabulary")
        if args.out:
            check_output(args.out, [path, *args.bags], args.force)
        kp, kd = robot.KP, robot.KD
        if args.policy:
            from efgcl_interface.artifact import load_artifact

            iface = load_artifact(args.policy).interface
            kp, kd = np.asarray(iface.kp, dtype=float), np.asarray(iface.kd, dtype=float)
        recs = [ir.load_recording(p) for p in args.bags]
    except (ValueError, OutputRefused, OSError) as exc:
        print(f"replay_gate: {exc}", file=sys.stderr)
        return 2
    result = gate(recs, identified, engines, args.max_rmse, kp, kd)
    for r in result["results"]:
        failed = [k for k, ok in r["checks"].items() if not ok]
        worst = max(r["joint_rmse_rad"], key=r["joint_rmse_rad"].get)
        sat = r["saturated_share_recorded"]
        print(
            f"[replay_gate] {Path(r['recording']).name} on {r['engine']}: mean joint RMSE "
            f"{r['mean_rmse_rad'] * 1e3:.1f} mrad (worst {worst} {r['joint_rmse_rad'][worst] * 1e3:.1f}), saturated "
            f"{r['saturated_share_replay']:.3f} replay vs {'-' if sat is None else f'{sat:.3f}'} recorded, command gap "
            f"max {r['timing']['command_gap_max_s'] * 1e3:.0f} ms"
            + (f", not modelled: {', '.join(r['not_modelled'])}" if r["not_modelled"] else "")
            + (": PASS" if r["pass"] else f": FAIL ({', '.join(failed)})")
        )
        print(f"RESULT replay_rmse_mrad_{r['engine']}_{Path(r['recording']).stem}={r['mean_rmse_rad'] * 1e3:.2f}")
    if args.out:
        Path(args.out).write_text(json.dumps(result, indent=2) + "\n")
    print(
        f"[replay_gate] {'PASS' if result['pass'] else 'FAIL'} (threshold {args.max_rmse * 1e3:.0f} mrad mean joint RMSE)"
    )
    return 0 if result["pass"] else 1


if __name__ == "__main__":
    raise SystemExit(main())
