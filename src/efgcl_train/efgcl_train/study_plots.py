"""A study's PNGs: learning curves per variant, and the outcome per variant (matplotlib, imported when drawn)."""

from __future__ import annotations

from pathlib import Path
from typing import Dict

import numpy as np

from .experiments import read_metrics
from .figures import save_figure
from .study_spec import runs_of


def plot(spec: Dict, curves: Dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(16, 4.2))
    for k, variant in enumerate(spec["variants"]):
        color = f"C{k % 10}"
        seeds = [s for (v, s) in curves if v == variant]
        if not seeds:
            continue
        xs = [np.array([c["iteration"] for c in curves[(variant, s)]]) for s in seeds]
        ys = [np.array([c["success_rate"] for c in curves[(variant, s)]]) for s in seeds]
        grid = np.arange(0, spec["iterations"] + 1, spec["eval"]["every"])
        # a run that stopped early keeps its last evaluated success rate to the budget's end
        interp = np.array([np.interp(grid, x, y, left=0.0) for x, y in zip(xs, ys)])
        mean, std = interp.mean(axis=0), interp.std(axis=0)
        axes[0].plot(grid, mean, color=color, label=f"{variant} ({len(seeds)} seed{'s' if len(seeds) > 1 else ''})")
        if len(seeds) > 1:
            axes[0].fill_between(grid, np.clip(mean - std, 0, 1), np.clip(mean + std, 0, 1), color=color, alpha=0.15)
        for s in seeds:
            m = read_metrics(next(r["dir"] for r in runs_of(spec) if r["variant"] == variant and r["seed"] == s))
            keep = m["iteration"] <= spec["iterations"]
            axes[1].plot(
                m["iteration"][keep],
                m["alpha"][keep],
                color=color,
                lw=1,
                alpha=0.8,
                label=variant if s == seeds[0] else None,
            )
            sr = m["success_rate"][keep]
            ok = ~np.isnan(sr)
            axes[2].plot(
                m["iteration"][keep][ok],
                _smooth(sr[ok]),
                color=color,
                lw=1,
                alpha=0.8,
                label=variant if s == seeds[0] else None,
            )
    axes[0].set(
        title=f"{spec['task']}: success rate, assist off (mean +- std over seeds)",
        xlabel="PPO iteration",
        ylabel="success rate",
        ylim=(-0.02, 1.05),
    )
    axes[0].axhline(spec["eval"]["threshold"], color="gray", lw=0.5, ls="--")
    axes[1].set(title="curriculum alpha (each seed)", xlabel="PPO iteration", ylabel="alpha", ylim=(-0.02, 1.05))
    axes[2].set(
        title="training success rate with the current assist (10-it mean)", xlabel="PPO iteration", ylim=(-0.02, 1.05)
    )
    axes[2].axhline(0.6, color="gray", lw=0.5, ls="--")
    for ax in axes:
        ax.legend(fontsize=7)
    save_figure(fig, path, 90)


def plot_outcomes(summary: Dict, path: Path) -> None:
    """One row a variant: final and best assist-off success, and iterations to the threshold (each seed a dot;
    a seed that never reached it is an x at the iteration cap)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    thr = int(summary["eval"]["threshold"] * 100)
    names = list(summary["variants"])
    cap = summary["iterations"]
    fig, axes = plt.subplots(1, 2, figsize=(12, 0.45 * len(names) + 1.4), sharey=True)
    for row, name in enumerate(names):
        runs = [r for r in summary["runs"] if r["variant"] == name]
        finals = [r["final_success"] for r in runs if r["final_success"] is not None]
        bests = [r["best_success"] for r in runs if r["best_success"] is not None]
        if not finals:  # no checkpoint evaluated yet
            continue
        first = not axes[0].patches  # label the bars once, for the legend
        axes[0].barh(
            row + 0.2, np.mean(bests), height=0.38, color="C0", alpha=0.35, label="best checkpoint" if first else None
        )
        axes[0].barh(row - 0.2, np.mean(finals), height=0.38, color="C0", label="last checkpoint" if first else None)
        axes[0].plot(finals, [row - 0.2] * len(finals), "k.", ms=4)
        axes[0].plot(bests, [row + 0.2] * len(bests), "k.", ms=4)
        reached = [r[f"iters_to_{thr}"] for r in runs if r[f"iters_to_{thr}"] is not None]
        missed = len(runs) - len(reached)
        if reached:
            axes[1].barh(row, np.mean(reached), height=0.5, color="C2")
            axes[1].plot(reached, [row] * len(reached), "k.", ms=4)
        if missed:
            axes[1].plot([cap] * missed, [row] * missed, "rx", ms=7)
        axes[1].text(cap * 1.02, row, f"{len(reached)}/{len(runs)}", va="center", fontsize=8)
    axes[0].set(
        yticks=range(len(names)),
        yticklabels=names,
        xlim=(0, 1.02),
        xlabel=f"assist-off success ({summary['eval']['final_episodes']} episodes at the last checkpoint)",
    )
    axes[0].axvline(summary["eval"]["threshold"], color="gray", lw=0.5, ls="--")
    axes[0].legend(fontsize=7, loc="lower right")
    axes[1].set(
        xlim=(0, cap * 1.12), xlabel=f"PPO iterations to {thr} % assist-off (x: not within {cap}; seeds reached)"
    )
    axes[0].invert_yaxis()
    save_figure(fig, path, 90, f"{summary['study']}: outcome per variant (bars: mean over seeds, dots: seeds)", 10)


def _smooth(y: np.ndarray, n: int = 10) -> np.ndarray:
    if len(y) < n:
        return y
    c = np.cumsum(np.insert(y, 0, 0.0))
    head = c[1:n] / np.arange(1, n)
    return np.concatenate([head, (c[n:] - c[:-n]) / n])
