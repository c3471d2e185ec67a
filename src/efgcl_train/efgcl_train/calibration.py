"""Automatic assist magnitude from the task target (beyond the paper).

The paper derives Jump's assist from the target height (f_jump, a free mass
pushed for the window's duration reaches the target apex) but hand-sets the
flips' (175 N, 300 N) and calls the choice of magnitude an open problem. The
same rule, measured instead of derived, works for any task: choose the
smallest multiplier s of the task's assist for which the assist *alone*
reaches the task target, i.e. the robot holding its default pose under PD
(alpha = 1, zero actions) ends its episodes at x >= x* on average over
randomised episodes. At alpha = 1 the assist then does the whole task, and the
curriculum hands the work over to the policy from there.

The search is a geometric grid of candidate multipliers, all simulated in one
batch (``KleiynEnv.assist_gain`` per env), refined around the first candidate
that reaches the target.
"""

from __future__ import annotations

import copy
from typing import Dict

import numpy as np
import torch

from .evaluate import run_episodes
from .factory import make_env


def assist_alone(cfg: Dict, scales: np.ndarray, reps: int = 8, seed: int = 0) -> Dict[str, np.ndarray]:
    """Mean task variable and mean (x - target) of `reps` randomised episodes per multiplier,
    the assist alone at alpha = 1 (zero actions: the default pose under PD)."""
    cfg = copy.deepcopy(cfg)
    cfg.setdefault("assist", {}).pop("auto_magnitude", None)  # sweep around the configured pattern
    cfg["assist"].pop("scale", None)
    scales = np.asarray(scales, dtype=np.float64)
    env = make_env(cfg, num_envs=len(scales) * reps, seed=seed, assist=True, truncate_first_episode=False)
    env.assist_gain[:] = env.as_state(np.repeat(scales, reps))
    env.set_alpha(1.0)
    zeros = torch.zeros(env.num_envs, env.num_actions, device=env.device)
    stats = run_episodes(env, lambda obs: zeros)
    x = stats["x"].reshape(len(scales), reps)
    margin = (stats["x"] - stats["command"]).reshape(len(scales), reps)
    return {
        "scale": scales,
        "x": x.mean(axis=1),
        "margin": margin.mean(axis=1),
        "fell": stats["terminated"].reshape(len(scales), reps).mean(axis=1),
    }


def calibrate_scale(
    cfg: Dict, lo: float = 0.25, hi: float = 4.0, points: int = 12, rounds: int = 3, reps: int = 8, seed: int = 0
) -> Dict:
    """The smallest multiplier in [lo, hi] whose assist alone reaches the target on average.

    Raises if even `hi` does not: the pattern (links, window) cannot do the task alone.
    """
    sweeps = []
    a, b = lo, hi
    best = None
    for _ in range(rounds):
        grid = np.geomspace(a, b, points)
        r = assist_alone(cfg, grid, reps=reps, seed=seed)
        sweeps.append({k: v.round(4).tolist() for k, v in r.items()})
        reached = np.nonzero(r["margin"] >= 0.0)[0]
        if len(reached) == 0:
            if best is None:
                raise RuntimeError(
                    f"the assist alone does not reach the target even at x{hi}: "
                    f"mean x - target {r['margin'][-1]:.3f} at the largest multiplier"
                )
            break
        i = int(reached[0])
        best = float(grid[i])
        if i == 0:
            break  # the target is reached at the bottom of the range already
        a, b = float(grid[i - 1]), float(grid[i])
    return {"scale": best, "lo": lo, "hi": hi, "points": points, "reps": reps, "seed": seed, "sweeps": sweeps}


def resolve_auto_magnitude(cfg: Dict, verbose: bool = True) -> Dict:
    """If the config asks for ``assist.auto_magnitude``, calibrate once and write the multiplier
    (and the sweep) into the config, so that checkpoints carry the number that was used."""
    assist = cfg.get("assist") or {}
    if not assist.get("auto_magnitude") or "scale" in assist:
        return cfg
    options = assist["auto_magnitude"] if isinstance(assist["auto_magnitude"], dict) else {}
    result = calibrate_scale(cfg, **options)
    assist["scale"] = round(result["scale"], 4)
    assist["calibration"] = {k: v for k, v in result.items() if k != "sweeps"} | {"last_sweep": result["sweeps"][-1]}
    cfg["assist"] = assist
    if verbose:
        from .factory import task_for

        print(f"auto assist magnitude: x{assist['scale']:.3f}: {task_for(cfg).assist.describe()}", flush=True)
    return cfg


def main(argv=None) -> int:
    import argparse
    import json

    from .config import load_config
    from .factory import task_for

    parser = argparse.ArgumentParser(
        prog="calibrate", description="What the assist alone does, and the automatic magnitude."
    )
    parser.add_argument("--task", default="backflip", help="task name or training config")
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="config override, e.g. assist.links=[FL_calf,FR_calf]",
    )
    parser.add_argument("--scales", type=float, nargs="*", default=[], help="multipliers of the task's assist to sweep")
    parser.add_argument("--reps", type=int, default=16, help="randomised episodes per multiplier")
    parser.add_argument("--auto", action="store_true", help="also run the automatic choice (as training does)")
    args = parser.parse_args(argv)
    from .config import set_override

    torch.set_num_threads(1)
    cfg = dict(load_config(args.task), threads=1)
    for item in args.set:
        set_override(cfg, item)
    print(f"assist: {task_for(cfg).assist.describe()}")
    if args.scales:
        r = assist_alone(cfg, args.scales, reps=args.reps)
        print(
            f"{'multiplier':>10} {'task x':>8} {'x - target':>10} {'fell':>5}   ({args.reps} episodes each, zero actions, alpha 1)"
        )
        for s, x, m, f in zip(r["scale"], r["x"], r["margin"], r["fell"]):
            print(f"{s:10.3f} {x:8.3f} {m:10.3f} {f:5.2f}")
    if args.auto:
        result = calibrate_scale(cfg)
        print(json.dumps({k: v for k, v in result.items() if k != "sweeps"}))
        print(
            f"automatic: {task_for(dict(cfg, assist={**(cfg.get('assist') or {}), 'scale': result['scale']})).assist.describe()}"
        )
    return 0


if __name__ == "__main__":
    import sys

    sys.exit(main())
