"""identify's files: identified.json, gaps.yaml, train_override.yaml, and report.md with its plots."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Dict, List

import numpy as np
import yaml

from efgcl_interface.gaps import GAPS
from kleiyn_description import robot

from . import identify_replay as ir

LATENCY = ir.LATENCY


def drawn_terms(results: Dict) -> Dict[str, Dict]:
    """The terms a gap file and training draw, each over an interval: the identified terms over their 95 %
    intervals, and a term the recordings do not tell over the interval they leave it (a student must survive
    what the robot could be; held at nominal, it would be a guess). The mass: the total is told where the
    payload is not; the links' scale then spans what the total leaves them, from (total low - payload high) to
    total high, and the payload its own interval; without a finite payload interval, the total as a mass
    scale and no payload."""
    out = dict(results["terms"])
    for u in results.get("not_identified", []):
        if u["term"] in GAPS and "low" in u:
            out[u["term"]] = {"low": u["low"], "high": u["high"]}
    total = results.get("total_mass_kg")
    if total and "payload_mass" not in results["terms"]:
        payload = out.get("payload_mass")
        low = total["low"] - (payload["high"] if payload else 0.0)
        out["mass_scale"] = {"low": low / robot.TOTAL_MASS, "high": total["high"] / robot.TOTAL_MASS}
    return out


def gap_file(terms: Dict[str, Dict]) -> Dict:
    """A campaign gap file: each identified term drawn over its 95 % interval (held to the vocabulary's ranges)."""
    from efgcl_interface.command import DEFAULT_DRIVER_NODE
    from efgcl_interface.gaps import check_gap_spec

    out = {}
    for name, t in terms.items():
        lo, hi = max(t["low"], GAPS[name].low), min(t["high"], GAPS[name].high)
        check_gap_spec(name, [lo, hi])
        out[name] = [float(lo), float(hi)]
    return {DEFAULT_DRIVER_NODE: out}  # a gap file's section, as campaign.load_gap_file reads it


def train_override(terms: Dict[str, Dict], control_dt: float) -> Dict:
    """The training randomisation (efgcl_train.env.Randomization) around the identified values, through the
    vocabulary's one mapping (efgcl_interface.gaps.training_randomization); a motor term only the env's driver
    actuators model sets them too (at the drivers' physics rate). The terms training does not randomise are
    listed."""
    from efgcl_interface.command import PHYSICS_RATE_HZ
    from efgcl_interface.gaps import DRIVER_ACTUATOR_FIELDS, TRAINING_RANGES, training_randomization

    ranges = {n: [t["low"], t["high"]] for n, t in terms.items()}
    # a motor term only the drivers' actuators model: the env runs them, and takes the latency in s as they do
    driver = any(TRAINING_RANGES.get(f) in ranges for f in DRIVER_ACTUATOR_FIELDS)
    r, missing = training_randomization(ranges, control_dt, latency_in_seconds=driver)
    env: Dict = {"randomization": r}
    if driver:
        env.update(actuator="driver", physics_rate_hz=PHYSICS_RATE_HZ)
    sets = [f"env.{k}={json.dumps(v)}" for k, v in env.items() if k != "randomization"]
    sets += [f"env.randomization.{k}={json.dumps(v)}" for k, v in r.items()]  # train --set, one each
    return {"env": env, "set": sets, "not_randomised_in_training": missing}


def _plots(out: Path, results: Dict, motors, body) -> List[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = []
    recs = results["recordings"]
    fig, axes = plt.subplots(len(recs), 1, figsize=(10, 2.6 * len(recs)), squeeze=False)
    x = np.arange(robot.NUM_JOINTS)
    for ax, r in zip(axes[:, 0], recs):
        ax.bar(x - 0.2, np.array(r["joint_rmse_nominal_rad"]) * 1e3, 0.4, label="nominal model")
        ax.bar(x + 0.2, np.array(r["joint_rmse_identified_rad"]) * 1e3, 0.4, label="identified")
        ax.set_xticks(x, robot.JOINT_NAMES, rotation=45, ha="right", fontsize=7)
        ax.set_ylabel("joint RMSE (mrad)")
        ax.set_title(Path(r["path"]).name, fontsize=9)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "residuals_per_joint.png", dpi=90)
    plt.close(fig)
    names.append("residuals_per_joint.png")
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.2))
    if body and body.get("objective"):
        axes[0].semilogy(body["objective"], marker=".")
        axes[0].set_xlabel("residual evaluation at an iterate")
        axes[0].set_ylabel("cost (sum of squares)")
        axes[0].set_title("body fit (replay)", fontsize=9)
    if motors:
        lat, cost = motors["latency_profile"]
        axes[1].semilogy(np.array(lat) * 1e3, cost, marker=".")
        axes[1].axvspan(motors["latency_interval"][0] * 1e3, motors["latency_interval"][1] * 1e3, alpha=0.2)
        axes[1].set_xlabel("command latency (ms)")
        axes[1].set_ylabel("effort cost")
        axes[1].set_title("latency profile at the fitted motor (95 % set shaded)", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "convergence.png", dpi=90)
    plt.close(fig)
    names.append("convergence.png")
    return names


def write_outputs(out: Path, results: Dict, motors, body) -> None:
    out.mkdir(parents=True, exist_ok=True)
    (out / "identified.json").write_text(json.dumps(results, indent=2, default=float) + "\n")
    drawn = drawn_terms(results)
    gaps = gap_file(drawn)
    (out / "gaps.yaml").write_text(
        "# identify: a campaign gap file over the identified terms' 95 % intervals and the intervals the recordings\n"
        "# leave the terms they do not tell (campaign --gaps)\n" + yaml.safe_dump(gaps, sort_keys=True)
    )
    override = train_override(drawn, robot.CONTROL_DT)
    (out / "train_override.yaml").write_text(
        "# identify: the training randomisation around the identified values (train --set env.randomization.*)\n"
        + yaml.safe_dump(override, sort_keys=True)
    )
    plots = _plots(out, results, motors, body)
    lines = ["# Identification report", ""]
    lines += [
        f"{len(results['recordings'])} recording(s), {results['replays']} replays, {results['wall_s']:.0f} s wall.",
        "",
    ]
    lines += ["Signals: " + ", ".join(results["signals"]) + ". Nothing under `sim/` was read.", ""]
    lines += ["| term | value | 95 % low | 95 % high |", "|---|---|---|---|"]
    for name, t in results["terms"].items():
        lines.append(f"| {name} | {t['value']:.4g} | {t['low']:.4g} | {t['high']:.4g} |")
    if results.get("total_mass_kg"):
        m = results["total_mass_kg"]
        lines.append(f"| total mass (kg) | {m['value']:.3f} | {m['low']:.3f} | {m['high']:.3f} |")
    lines += ["", "Not identified:", ""]
    lines += [
        f"- {u['term']}: {u['why']}"
        + (
            f"; gaps.yaml and training draw it over [{u['low']:.3g}, {u['high']:.3g}]"
            if u["term"] in GAPS and "low" in u
            else ""
        )
        for u in results["not_identified"]
    ]
    lines += [
        "",
        "| recording | kind | window (s) | mean joint RMSE nominal (mrad) | identified (mrad) |",
        "|---|---|---|---|---|",
    ]
    for r in results["recordings"]:
        lines.append(
            f"| {Path(r['path']).name} | {r.get('kind', '')} | {r['window_s']:.2f} of {r['duration_s']:.2f} | "
            f"{np.mean(r['joint_rmse_nominal_rad']) * 1e3:.1f} | {np.mean(r['joint_rmse_identified_rad']) * 1e3:.1f} |"
        )
    lines += [""] + [f"![{p}]({p})" for p in plots] + [""]
    (out / "report.md").write_text("\n".join(lines))
