"""Sim-vs-real comparison of two recordings that follow the driver contract.

    ros2 run efgcl_tools compare SIM.mcap REAL.mcap --out report/

Aligns both runs on the policy start event (the /policy/state RUNNING
message, mapped onto each driver's clock), resamples every signal to one
500 Hz clock, and writes report.md + PNG plots: per-joint position RMSE and
max error between the runs, commanded-vs-measured tracking in each run, IMU
orientation and angular rate, apex and landing from ground truth when both
runs have it, and a one-line verdict.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Dict

import numpy as np

from efgcl_interface.artifact import ArtifactError, load_artifact
from efgcl_interface.command import SENSOR_RATE_HZ
from efgcl_interface.joints import JointOrder
from efgcl_interface.success import tilt

from .analysis import RecordingError, Run, driver_time_at, judge_run, load_run, policy_start

RATE = SENSOR_RATE_HZ  # the comparison grid: the drivers' sensor rate
JOINT_RMSE_LIMIT = 0.1  # rad: above this mean per-joint RMSE the runs are called different


def aligned(run: Run, before: float, after: float) -> Dict[str, np.ndarray]:
    t0 = policy_start(run)
    grid = np.arange(-before, after, 1.0 / RATE)
    out = {"t": grid, "q": np.stack([np.interp(grid, run.t_js - t0, run.q[:, j]) for j in range(run.q.shape[1])], 1)}
    if len(run.t_cmd):
        t_cmd = np.array([driver_time_at(run, t) for t in run.t_cmd]) - t0
        out["q_cmd"] = np.stack([np.interp(grid, t_cmd, run.q_cmd[:, j]) for j in range(run.q_cmd.shape[1])], 1)
    if len(run.t_imu):
        out["tilt"] = np.interp(grid, run.t_imu - t0, tilt(run.imu_quat))
        out["gyro"] = np.stack([np.interp(grid, run.t_imu - t0, run.imu_gyro[:, k]) for k in range(3)], 1)
    if len(run.t_com):
        out["com_z"] = np.interp(grid, run.t_com - t0, run.com[:, 2])
    return out


def compare(sim_path: str, real_path: str, out_dir: str, target: float = None, policy: str = None) -> Dict:
    """Compare two runs; with the student (``policy``) both are also judged by its success test over
    its episode length (target: its command range's middle unless given)."""
    sim, real = load_run(sim_path), load_run(real_path)
    iface = load_artifact(policy).interface if policy else None
    episode = iface.episode_length_s if iface else 2.0
    if iface is not None and target is None:
        target = sum(iface.command_range) / 2
    if sim.joint_names != real.joint_names and sorted(sim.joint_names) != sorted(real.joint_names):
        raise RecordingError(f"the recordings have different joints: {sim.joint_names} vs {real.joint_names}")
    a, b = aligned(sim, 0.5, episode + 0.5), aligned(real, 0.5, episode + 0.5)
    order = JointOrder(sim.joint_names).taken_from(real.joint_names)
    b["q"] = b["q"][:, order]
    if "q_cmd" in b:
        b["q_cmd"] = b["q_cmd"][:, order]
    err = a["q"] - b["q"]
    rmse = np.sqrt(np.mean(err**2, axis=0))
    report = {
        "sim": sim_path,
        "real": real_path,
        "joints": sim.joint_names,
        "joint_rmse_rad": rmse.tolist(),
        "joint_max_error_rad": np.max(np.abs(err), axis=0).tolist(),
    }
    for name, run in (("sim", a), ("real", b)):
        if "q_cmd" in run:
            report[f"{name}_tracking_rmse_rad"] = np.sqrt(np.mean((run["q_cmd"] - run["q"]) ** 2, axis=0)).tolist()
    if "tilt" in a and "tilt" in b:
        report["tilt_rmse_rad"] = float(np.sqrt(np.mean((a["tilt"] - b["tilt"]) ** 2)))
        report["gyro_rmse_rad_s"] = np.sqrt(np.mean((a["gyro"] - b["gyro"]) ** 2, axis=0)).tolist()
    # both runs judged from the same source: the onboard estimate, which every recording's sensors give (a real
    # robot has no ground truth); the simulator's ground truth as well where both runs have it
    both_truth = all(len(r.t_gt) and len(r.t_com) for r in (sim, real))
    for name, run in (("sim", sim), ("real", real)):
        if iface is None:
            break
        try:
            judged = judge_run(run, iface.success_test(), target, episode)
        except RecordingError as exc:
            report[f"{name}_task"] = {"error": str(exc)}
            continue
        estimate = judged.get("estimate")
        report[f"{name}_task"] = dict(estimate, source="onboard estimate") if estimate else {"error": "no estimate"}
        if both_truth:
            report[f"{name}_task_ground_truth"] = {k: v for k, v in judged.items() if k != "estimate"}
    mean_rmse = float(np.mean(rmse))
    same = mean_rmse < JOINT_RMSE_LIMIT
    tasks = [report[k].get("success") for k in ("sim_task", "real_task") if k in report]
    verdict = (
        f"{'CONSISTENT' if same else 'DIFFERENT'}: mean joint RMSE {mean_rmse:.3f} rad "
        f"({'<' if same else '>='} {JOINT_RMSE_LIMIT} rad)"
    )
    if tasks:
        verdict += "; task success sim/real (onboard estimate): " + "/".join(str(t) for t in tasks)
        if both_truth:
            truth = [report[f"{k}_task_ground_truth"].get("success") for k in ("sim", "real")]
            verdict += " (ground truth: " + "/".join(str(t) for t in truth) + ")"
    report["verdict"] = verdict
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    _plots(a, b, sim.joint_names, out)
    _markdown(report, out / "report.md")
    import json

    (out / "report.json").write_text(json.dumps(report, indent=2))
    return report


def _plots(a, b, names, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(5, 3, figsize=(13, 13), sharex=True)
    for j, name in enumerate(names):
        ax = axes.flat[j]
        ax.plot(a["t"], a["q"][:, j], label="sim")
        ax.plot(b["t"], b["q"][:, j], label="real")
        if "q_cmd" in a:
            ax.plot(a["t"], a["q_cmd"][:, j], ":", color="C0", lw=0.8, label="sim command")
        if "q_cmd" in b:
            ax.plot(b["t"], b["q_cmd"][:, j], ":", color="C1", lw=0.8, label="real command")
        ax.set_title(name, fontsize=9)
    axes.flat[0].legend(fontsize=7)
    ax = axes.flat[13]
    if "tilt" in a and "tilt" in b:
        ax.plot(a["t"], a["tilt"], label="sim")
        ax.plot(b["t"], b["tilt"], label="real")
        ax.set_title("IMU tilt [rad]", fontsize=9)
    ax = axes.flat[14]
    if "com_z" in a and "com_z" in b:
        ax.plot(a["t"], a["com_z"], label="sim")
        ax.plot(b["t"], b["com_z"], label="real")
        ax.set_title("CoM height [m] (ground truth)", fontsize=9)
    for ax in axes[-1]:
        ax.set_xlabel("time since policy start [s]")
    fig.tight_layout()
    fig.savefig(out / "joints_imu_com.png", dpi=70)
    plt.close(fig)


def _markdown(r: Dict, path: Path) -> None:
    lines = [
        f"# Sim vs real: {Path(r['sim']).name} vs {Path(r['real']).name}",
        "",
        f"**{r['verdict']}**",
        "",
        "Aligned on the policy start (t = 0), resampled at 500 Hz, from -0.5 s to the end of the motion + 0.5 s.",
        "",
        "| joint | position RMSE (rad) | max error (rad) |"
        + (" sim tracking RMSE | real tracking RMSE |" if "sim_tracking_rmse_rad" in r else ""),
        "|---|---|---|" + ("---|---|" if "sim_tracking_rmse_rad" in r else ""),
    ]
    for i, name in enumerate(r["joints"]):
        row = f"| {name} | {r['joint_rmse_rad'][i]:.4f} | {r['joint_max_error_rad'][i]:.4f} |"
        if "sim_tracking_rmse_rad" in r and "real_tracking_rmse_rad" in r:
            row += f" {r['sim_tracking_rmse_rad'][i]:.4f} | {r['real_tracking_rmse_rad'][i]:.4f} |"
        lines.append(row)
    if "tilt_rmse_rad" in r:
        lines += [
            "",
            f"IMU tilt RMSE {r['tilt_rmse_rad']:.4f} rad; angular rate RMSE (x, y, z) "
            + ", ".join(f"{v:.3f}" for v in r["gyro_rmse_rad_s"])
            + " rad/s",
        ]
    from .analysis import describe_metrics

    for name in ("sim", "real"):
        for key, source in ((f"{name}_task", "onboard estimate"), (f"{name}_task_ground_truth", "ground truth")):
            m = r.get(key)
            if m and "success" in m:
                lines.append(f"- {name}, {source}: {describe_metrics(m)} ({m['success_test']})")
    lines += ["", "![joints, IMU and CoM](joints_imu_com.png)", ""]
    path.write_text("\n".join(lines))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="compare", description=__doc__.splitlines()[0])
    parser.add_argument("sim")
    parser.add_argument("real")
    parser.add_argument("--out", default="report")
    parser.add_argument(
        "--policy",
        default=None,
        help="the student both runs used: its success test and episode length judge the motions",
    )
    parser.add_argument("--target", type=float, default=None, help="the task command (default: the policy's mid range)")
    args = parser.parse_args(argv)
    out = Path(args.out)
    try:  # before the recordings are read: the report must have somewhere to go
        out.mkdir(parents=True, exist_ok=True)
        if not os.access(out, os.W_OK):
            raise PermissionError(13, "not writable")
    except OSError as exc:
        print(f"compare: --out {out}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    try:
        report = compare(args.sim, args.real, args.out, args.target, args.policy)
    except (RecordingError, ArtifactError) as exc:
        print(f"compare: {exc}", file=sys.stderr)
        return 2
    print(report["verdict"])
    print(f"report: {Path(args.out) / 'report.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
