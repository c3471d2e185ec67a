"""Value-function analysis (the paper's Fig. on critic values): how soon does the critic
know what a successful motion is worth?

1. A fixed reference motion: one successful episode of a trained teacher with the assist
   off at a fixed command; its critic observations (policy + privileged) are recorded.
2. Every chosen checkpoint of every run evaluates its critic along that same motion
   (each checkpoint with its own observation normaliser).
3. Distance to the run's final critic: mean_t |V_k(t) - V_final(t)| / mean_t |V_final(t)|,
   and the same distance to the reference teacher's critic (one converged critic for all runs).

``value_analysis --reference runs/compare_jump/efgcl_s0/model_300.pt --runs runs/compare_jump/*_s*``
writes JSON and a PNG.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path
from typing import Dict, List, Optional

import numpy as np
import torch
from tensordict import TensorDict

from .evaluate import load_teacher
from .experiments import checkpoint_iterations
from .factory import make_env, make_runner, on_cpu_backend
from .figures import save_figure


def record_reference(checkpoint: str, command: Optional[float] = None, seed: int = 4242, tries: int = 16) -> Dict:
    """Critic observations of the first successful episode of `checkpoint` (assist off) at `command`
    (default: the middle of the task's command range)."""
    env, policy, _ = load_teacher(checkpoint, tries, seed)
    if command is None:
        command = float(np.mean(env.task.command_range))
    env.reset()
    env.set_commands(command)
    obs = env.get_observations()
    frames: List[TensorDict] = []
    done_at = np.full(tries, -1)
    success = np.zeros(tries, dtype=bool)
    x = np.zeros(tries)
    with torch.inference_mode():
        for step in range(env.max_episode_length):
            frames.append(obs.clone())
            obs, _, dones, _ = env.step(policy(obs))
            stats = env.pop_completed()
            for i, e in enumerate(stats.get("env_id", [])):
                if done_at[e] < 0:
                    done_at[e], success[e], x[e] = step + 1, bool(stats["success"][i]), float(stats["x"][i])
            if (done_at >= 0).all():
                break
    ok = np.nonzero(success & (done_at == env.max_episode_length))[0]
    if len(ok) == 0:
        raise RuntimeError(f"{checkpoint}: no successful full-length episode at command {command} in {tries} tries")
    k = int(ok[0])
    length = int(done_at[k])
    return {
        "policy": np.stack([f["policy"][k].numpy() for f in frames[:length]]),
        "privileged": np.stack([f["privileged"][k].numpy() for f in frames[:length]]),
        "x": x[k],
        "command": command,
        "control_dt": env.control_dt,
        "checkpoint": str(checkpoint),
    }


def checkpoint_values(folder: Path, reference: Dict, iterations: List[int]) -> Dict[int, np.ndarray]:
    """V(s_t) along the reference for each checkpoint iteration of one run."""
    cfg = on_cpu_backend(
        torch.load(folder / f"model_{iterations[0]}.pt", weights_only=False, map_location="cpu")["config"]
    )
    env = make_env(cfg, num_envs=1, seed=0, truncate_first_episode=False)
    runner = make_runner(cfg, None, env=env, verbose=False)
    obs = TensorDict(
        {"policy": torch.from_numpy(reference["policy"]), "privileged": torch.from_numpy(reference["privileged"])},
        batch_size=[len(reference["policy"])],
    )
    out = {}
    for it in iterations:
        runner.load(folder / f"model_{it}.pt", restore_rng=False)
        runner.alg.eval_mode()
        with torch.inference_mode():
            out[it] = runner.alg.critic(obs).squeeze(-1).numpy().astype(np.float64)
    return out


def analyse(reference_ckpt: str, runs: List[Path], command: Optional[float], every: int, out: Path) -> Dict:
    reference = record_reference(reference_ckpt, command)
    result = {
        "reference": {
            "checkpoint": reference_ckpt,
            "command": command,
            "x": reference["x"],
            "steps": len(reference["policy"]),
        },
        "runs": {},
    }
    ref_it = int(re.match(r"model_(\d+)\.pt$", Path(reference_ckpt).name).group(1))
    v_ref = checkpoint_values(Path(reference_ckpt).parent, reference, [ref_it])[ref_it]
    ref_scale = float(np.mean(np.abs(v_ref)))
    values = {}
    for folder in runs:
        its = checkpoint_iterations(folder, every)  # the last one is the run's "final" critic
        v = checkpoint_values(folder, reference, its)
        final = v[its[-1]]
        scale = float(np.mean(np.abs(final)))
        method = json.loads((folder / "config.json").read_text())["method"]
        result["runs"][folder.name] = {
            "method": method,
            "iterations": its,
            "distance_to_final": [float(np.mean(np.abs(v[i] - final)) / scale) for i in its],
            # against one converged critic for all runs: the reference teacher's own
            "distance_to_reference_critic": [float(np.mean(np.abs(v[i] - v_ref)) / ref_scale) for i in its],
            "value_at_start": [float(v[i][0]) for i in its],
        }
        values[folder.name] = v
    out.mkdir(parents=True, exist_ok=True)
    task = json.loads((runs[0] / "config.json").read_text())["task"]
    (out / f"value_analysis_{task}.json").write_text(json.dumps(result, indent=1))
    plot(result, values, reference, out / f"value_analysis_{task}.png")
    return result


def plot(result: Dict, values: Dict, reference: Dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 4, figsize=(21, 4.2))
    t = np.arange(len(reference["policy"])) * reference["control_dt"]
    cmap = plt.get_cmap("viridis")
    for ax, method in zip(axes[:2], ("efgcl", "baseline")):
        name = next((n for n, r in result["runs"].items() if r["method"] == method), None)
        if name is None:
            continue
        its = result["runs"][name]["iterations"]
        for i, it in enumerate(its):
            ax.plot(
                t,
                values[name][it],
                color=cmap(i / max(1, len(its) - 1)),
                lw=1,
                label=f"it {it}" if (i % max(1, len(its) // 6) == 0 or it == its[-1]) else None,
            )
        ax.set(title=f"{name}: critic value along the reference motion", xlabel="time in episode (s)", ylabel="V")
        ax.legend(fontsize=7)
    for ax, key, title in (
        (axes[2], "distance_to_final", "distance to the run's own final critic"),
        (axes[3], "distance_to_reference_critic", "distance to the reference teacher's critic"),
    ):
        for method, color in (("efgcl", "C0"), ("baseline", "C3")):
            runs = [r for r in result["runs"].values() if r["method"] == method]
            if not runs:
                continue
            # runs may end at different iterations (early stops): statistics over the runs that reached each one
            its = np.array(sorted({i for r in runs for i in r["iterations"]}))
            d = np.full((len(runs), len(its)), np.nan)
            for k, r in enumerate(runs):
                d[k, np.searchsorted(its, r["iterations"])] = r[key]
            ax.plot(
                its,
                np.nanmean(d, axis=0),
                color=color,
                marker=".",
                ms=3,
                label=f"{method} ({len(runs)} seeds, min-max band)",
            )
            ax.fill_between(its, np.nanmin(d, axis=0), np.nanmax(d, axis=0), color=color, alpha=0.2)
        ax.set(title=title, xlabel="PPO iteration", ylabel="mean |V_k - V| / mean |V|")
        ax.axhline(0.1, color="gray", lw=0.5, ls="--")
        ax.legend(fontsize=8)
    title = (
        f"reference: {Path(reference['checkpoint']).parent.name}/{Path(reference['checkpoint']).name}, "
        f"command {reference['command']:.3f}, reached {reference['x']:.3f}"
    )
    save_figure(fig, path, 90, title)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="value_analysis", description="Critic values along a fixed reference motion.")
    parser.add_argument(
        "--reference", required=True, help="teacher checkpoint whose successful episode is the reference"
    )
    parser.add_argument("--runs", nargs="+", required=True, help="run folders whose checkpoints are analysed")
    parser.add_argument("--command", type=float, default=None, help="default: the middle of the task's command range")
    parser.add_argument("--every", type=int, default=20)
    parser.add_argument("--out", default="results")
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    result = analyse(args.reference, [Path(r) for r in args.runs], args.command, args.every, Path(args.out))
    for name, r in result["runs"].items():
        own = next((it for it, d in zip(r["iterations"], r["distance_to_final"]) if d < 0.1), None)
        ref = next((it for it, d in zip(r["iterations"], r["distance_to_reference_critic"]) if d < 0.1), None)
        print(f"{name}: first iteration within 10 % of its final critic: {own}; of the reference critic: {ref}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
