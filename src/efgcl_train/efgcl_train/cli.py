"""Command-line entry points: train, evaluate, compare_methods, benchmark."""

from __future__ import annotations

import argparse
import json
import sys


def _set(cfg, dotted: str) -> None:
    """Apply an override KEY.SUB=VALUE (VALUE parsed as YAML)."""
    import yaml

    key, _, value = dotted.partition("=")
    node = cfg
    parts = key.split(".")
    for part in parts[:-1]:
        node = node.setdefault(part, {})
    node[parts[-1]] = yaml.safe_load(value)


def train_main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="train", description="Train an EFGCL (or baseline) PPO teacher.")
    parser.add_argument("--task", default="jump", help="task name or path to a YAML config (config/train/TASK.yaml)")
    parser.add_argument("--method", choices=["efgcl", "baseline"], help="override the config's method")
    parser.add_argument("--seed", type=int)
    parser.add_argument("--iterations", type=int, help="stop after this many PPO iterations in total")
    parser.add_argument("--budget", type=float, help="stop after this many seconds of training wall time in total")
    parser.add_argument("--log-dir", help="run folder (default runs/TASK/METHOD_sSEED)")
    parser.add_argument("--no-resume", action="store_true", help="start afresh even if the folder has a checkpoint")
    parser.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="config override, e.g. env.num_envs=256"
    )
    args = parser.parse_args(argv)
    from .train import load_config, train

    cfg = load_config(args.task)
    for item in args.set:
        _set(cfg, item)
    if args.method:
        cfg["method"] = args.method
    if args.seed is not None:
        cfg["seed"] = args.seed
    log_dir = args.log_dir or f"runs/{cfg['task']}/{cfg['method']}_s{cfg['seed']}"
    train(cfg, log_dir, resume=not args.no_resume, max_iterations=args.iterations, wall_budget_s=args.budget)
    print(f"checkpoints and logs in {log_dir}")
    return 0


def evaluate_main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="evaluate", description="Evaluate a checkpoint with the assist off.")
    parser.add_argument("checkpoint")
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--seed", type=int, default=12345)
    parser.add_argument("--assist", action="store_true", help="keep the checkpoint's current assist on")
    parser.add_argument("--json", help="write the result here")
    args = parser.parse_args(argv)
    from .evaluate import evaluate_checkpoint

    result = evaluate_checkpoint(args.checkpoint, episodes=args.episodes, seed=args.seed, assist=args.assist)
    print(json.dumps(result, indent=2))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(result, f, indent=2)
    return 0


def compare_main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="compare_methods", description="Train seeds of EFGCL and the baseline, plot.")
    parser.add_argument("--task", default="jump")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--budget", type=float, default=600.0, help="wall seconds per run")
    parser.add_argument("--iterations", type=int, default=10000)
    parser.add_argument("--out", default=None, help="folder for runs and plots (default runs/compare_TASK)")
    parser.add_argument("--plot-only", action="store_true")
    args = parser.parse_args(argv)
    from .experiments import compare

    compare(
        args.task, args.seeds, args.budget, args.iterations, args.out or f"runs/compare_{args.task}", args.plot_only
    )
    return 0


def distill_main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="distill", description="Distil a teacher into a proprioceptive student and export it."
    )
    parser.add_argument("teacher", help="teacher checkpoint (model_*.pt)")
    parser.add_argument("--out", default="policies/jump_student.pt", help="TorchScript artifact to write")
    parser.add_argument("--iterations", type=int, default=150)
    parser.add_argument("--history", type=int, default=5)
    parser.add_argument("--envs", type=int, default=512)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--eval-episodes", type=int, default=200)
    parser.add_argument("--work-dir", default=None, help="logs and intermediate student (default runs/distill_TASK)")
    args = parser.parse_args(argv)
    from .distill import DistillConfig, distill_and_export

    cfg = DistillConfig(history=args.history, num_envs=args.envs, iterations=args.iterations, seed=args.seed)
    distill_and_export(args.teacher, args.out, cfg, args.work_dir, args.threads, args.eval_episodes)
    return 0


def benchmark_main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="benchmark", description="Print env and PPO throughput.")
    parser.add_argument("--envs", type=int, default=512)
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args(argv)
    from .benchmark import run

    run(args.envs, args.threads)
    return 0


if __name__ == "__main__":
    sys.exit(train_main())
