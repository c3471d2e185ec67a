"""Multi-seed comparison of EFGCL and the baseline (same PPO, no assist).

For each (method, seed) it trains a run with the same iteration budget
(resuming a run folder that already has checkpoints), then evaluates every
saved checkpoint with the assist OFF, so both methods are judged the same way.
It writes summary.json, summary.md and PNG plots (learning curves with their
spread, assist-off success, and EFGCL's alpha / success-rate transitions).
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Dict, List, Optional

import numpy as np

from .evaluate import evaluate_checkpoint
from .train import load_config, train

METHODS = ("efgcl", "baseline")


def run_dir(out: Path, method: str, seed: int) -> Path:
    return out / f"{method}_s{seed}"


def read_metrics(folder: Path) -> Dict[str, np.ndarray]:
    import csv

    rows = list(csv.DictReader(open(folder / "metrics.csv")))
    out: Dict[str, np.ndarray] = {}
    for key in rows[0]:
        out[key] = np.array([float(r[key]) if r[key] != "" else np.nan for r in rows])
    return out


def saved_iterations(folder: Path) -> List[int]:
    """Iterations of the periodic checkpoints model_<N>.pt in a run folder, ascending."""
    return sorted(int(m.group(1)) for p in folder.glob("model_*.pt") if (m := re.match(r"model_(\d+)\.pt$", p.name)))


def checkpoint_iterations(folder: Path, every: int, cap: Optional[int] = None) -> List[int]:
    """Every `every`-th saved iteration up to `cap`, and the run's last one (early stop, budget)."""
    its = [i for i in saved_iterations(folder) if cap is None or i <= cap]
    chosen = [i for i in its if i % every == 0]
    if its and its[-1] not in chosen:
        chosen.append(its[-1])
    return chosen


def eval_curve(folder: Path, episodes: int = 128, seed: int = 999) -> List[Dict]:
    """Assist-off success of every periodic checkpoint, cached in eval_curve.json."""
    cache = folder / "eval_curve.json"
    done = {r["iteration"]: r for r in (json.loads(cache.read_text()) if cache.exists() else [])}
    its = saved_iterations(folder)
    for it in its:
        if it not in done:
            r = evaluate_checkpoint(str(folder / f"model_{it}.pt"), episodes=episodes, seed=seed)
            done[it] = {
                "iteration": it,
                "success_rate": r["success_rate"],
                "fall_rate": r["fall_rate"],
                "train_alpha": r["train_alpha"],
            }
            cache.write_text(json.dumps([done[k] for k in sorted(done)], indent=1))
    return [done[k] for k in sorted(done)]


def first_reaching(curve: List[Dict], threshold: float) -> Optional[int]:
    for row in curve:
        if row["success_rate"] >= threshold:
            return row["iteration"]
    return None


def compare(
    task: str, seeds: List[int], budget_s: float, iterations: int, out: str, plot_only: bool = False, threads: int = 2
) -> Dict:
    out_dir = Path(out)
    out_dir.mkdir(parents=True, exist_ok=True)
    base = load_config(task)
    if not plot_only:
        for seed in seeds:
            for method in METHODS:
                cfg = dict(base, method=method, seed=seed, threads=threads)
                print(
                    f"=== {task} {method} seed {seed}: up to {iterations} iterations / {budget_s:.0f} s ===", flush=True
                )
                train(
                    cfg,
                    str(run_dir(out_dir, method, seed)),
                    resume=True,
                    max_iterations=iterations,
                    wall_budget_s=budget_s,
                )
    summary: Dict = {"task": task, "seeds": seeds, "iterations": iterations, "budget_s": budget_s, "runs": {}}
    for method in METHODS:
        for seed in seeds:
            folder = run_dir(out_dir, method, seed)
            if not (folder / "metrics.csv").exists():
                continue
            m = read_metrics(folder)
            curve = eval_curve(folder)
            summary["runs"][f"{method}_s{seed}"] = {
                "method": method,
                "seed": seed,
                "iterations": int(m["iteration"][-1]),
                "wall_s": float(m["wall_s"][-1]),
                "iters_to_60": first_reaching(curve, 0.6),
                "iters_to_90": first_reaching(curve, 0.9),
                "final_success_assist_off": curve[-1]["success_rate"] if curve else None,
                "final_alpha": float(m["alpha"][-1]),
            }
    for method in METHODS:
        runs = [r for r in summary["runs"].values() if r["method"] == method]
        reach = [r["iters_to_60"] for r in runs if r["iters_to_60"] is not None]
        summary[method] = {
            "runs": len(runs),
            "reached_60": len(reach),
            "mean_iters_to_60": float(np.mean(reach)) if reach else None,
            "mean_final_success": float(np.mean([r["final_success_assist_off"] for r in runs])) if runs else None,
        }
    e, b = summary["efgcl"]["mean_iters_to_60"], summary["baseline"]["mean_iters_to_60"]
    summary["baseline_over_efgcl_iters_to_60"] = (b / e) if (e and b) else None
    (out_dir / "summary.json").write_text(json.dumps(summary, indent=2))
    write_markdown(summary, out_dir / "summary.md")
    plot(out_dir, seeds, task)
    print(json.dumps({k: v for k, v in summary.items() if k != "runs"}, indent=2))
    return summary


def write_markdown(summary: Dict, path: Path) -> None:
    lines = [
        f"# {summary['task']}: EFGCL vs baseline ({len(summary['seeds'])} seeds, "
        f"{summary['iterations']} iterations max)",
        "",
        "Success is measured with the assist off on every saved checkpoint (128 episodes each).",
        "",
        "| run | iterations | wall s | iters to 60 % | iters to 90 % | final success | final alpha |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, r in summary["runs"].items():
        lines.append(
            f"| {name} | {r['iterations']} | {r['wall_s']:.0f} | {r['iters_to_60']} | {r['iters_to_90']} | "
            f"{r['final_success_assist_off']:.2f} | {r['final_alpha']:.2f} |"
        )
    lines += ["", f"Baseline / EFGCL mean iterations to 60 %: {summary['baseline_over_efgcl_iters_to_60']}"]
    path.write_text("\n".join(lines) + "\n")


def _band(ax, x_list, y_list, label, color):
    n = min(len(x) for x in x_list)
    x = x_list[0][:n]
    y = np.array([y[:n] for y in y_list])
    mean, std = np.nanmean(y, axis=0), np.nanstd(y, axis=0)
    ax.plot(x, mean, color=color, label=label)
    ax.fill_between(x, mean - std, mean + std, color=color, alpha=0.2)


def plot(out_dir: Path, seeds: List[int], task: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(15, 4))
    for method, color in zip(METHODS, ("C0", "C3")):
        folders = [run_dir(out_dir, method, s) for s in seeds if (run_dir(out_dir, method, s) / "metrics.csv").exists()]
        if not folders:
            continue
        ms = [read_metrics(f) for f in folders]
        # returns are logged only on iterations where episodes ended: carry the last value forward
        rets = []
        for m in ms:
            r = m["mean_return"].copy()
            for i in range(1, len(r)):
                if np.isnan(r[i]):
                    r[i] = r[i - 1]
            rets.append(r)
        _band(axes[0], [m["iteration"] for m in ms], rets, method, color)
        curves = [eval_curve(f) for f in folders]
        _band(
            axes[1],
            [np.array([c["iteration"] for c in cv]) for cv in curves],
            [np.array([c["success_rate"] for c in cv]) for cv in curves],
            method,
            color,
        )
        if method == "efgcl":
            for i, m in enumerate(ms):
                axes[2].plot(m["iteration"], m["alpha"], color="C0", alpha=0.8, label="alpha" if i == 0 else None)
                axes[2].plot(
                    m["iteration"],
                    m["success_rate"],
                    ".",
                    color="C2",
                    ms=2,
                    label="training success rate (with assist)" if i == 0 else None,
                )
    axes[0].set(title=f"{task}: episode return (mean +- std over seeds)", xlabel="PPO iteration", ylabel="return")
    axes[1].set(
        title="success rate, assist off (checkpoints)", xlabel="PPO iteration", ylabel="success rate", ylim=(0, 1.05)
    )
    axes[1].axhline(0.6, color="gray", lw=0.5)
    axes[2].set(title="EFGCL curriculum: alpha and success rate", xlabel="PPO iteration", ylim=(0, 1.05))
    axes[2].axhline(0.6, color="gray", lw=0.5, ls="--")
    for ax in axes:
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out_dir / f"{task}_comparison.png", dpi=90)
    plt.close(fig)
