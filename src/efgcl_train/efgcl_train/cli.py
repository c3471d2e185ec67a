"""Command-line entry points: train, evaluate, compare_methods, benchmark."""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path


def positive_int(text: str) -> int:
    """An argparse type: an integer >= 1 (argparse says which flag and exits 2 otherwise)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{value} is not >= 1")
    return value


GAPS_HELP = (
    "a gap file (campaign --gaps, identify's gaps.yaml): the randomisation covers its ranges, through the gap "
    "vocabulary (efgcl_interface.gaps.training_randomization); the terms training does not model are listed"
)


def gap_randomization(path: str, actuator: str = "position") -> dict:
    """The Randomization fields a gap file's ranges map to; says which, and which terms training leaves out.
    With the drivers' actuators the command latency is drawn in s as the drivers have it (and latency_steps
    cleared); with the servos, in whole control periods around it."""
    from efgcl_interface.gaps import load_gap_file, training_randomization
    from kleiyn_description import robot

    seconds = actuator == "driver"
    fields, missing = training_randomization(load_gap_file(path)[0], robot.CONTROL_DT, latency_in_seconds=seconds)
    shown = ", ".join(f"{k}={v}" for k, v in fields.items())
    print(f"randomisation from {path}: {shown}; not randomised in training: {missing or 'none'}", flush=True)
    return fields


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
    parser.add_argument("--gaps", metavar="FILE", help=GAPS_HELP)
    parser.add_argument(
        "--respot",
        type=float,
        metavar="ALPHA",
        help="on resuming, bring the spotter back: restart the curriculum where the assist is ALPHA (0 < ALPHA <= 1) "
        "and let it fade again (a fine-tune on a robot the teacher no longer succeeds on); a later resume "
        "without it continues where the curriculum stands",
    )
    args = parser.parse_args(argv)
    import copy

    from .config import check_config, load_config, set_override
    from .train import train

    try:
        cfg = load_config(args.task)
        if args.gaps:  # first: a --set may still change what the gap file set
            ranges = gap_randomization(args.gaps, cfg["env"].get("actuator", "position"))
            cfg["env"]["randomization"] = {**(cfg["env"].get("randomization") or {}), **ranges}
        for item in args.set:
            set_override(cfg, item)
        check_config(copy.deepcopy(cfg))
    except (ValueError, FileNotFoundError) as exc:
        parser.error(str(exc))
    if args.method:
        cfg["method"] = args.method
    if args.seed is not None:
        cfg["seed"] = args.seed
    log_dir = args.log_dir or f"runs/{cfg['task']}/{cfg['method']}_s{cfg['seed']}"
    if args.respot is not None:
        if not 0.0 < args.respot <= 1.0:
            parser.error(f"--respot {args.respot:g}: an assist in (0, 1]")
        if cfg["method"] == "baseline":
            parser.error("--respot: the baseline has no curriculum (method: baseline)")
        if args.no_resume or not (Path(log_dir) / "model_latest.pt").exists():
            parser.error(f"--respot restarts a resumed run's curriculum: {log_dir}/model_latest.pt to resume from")
    from .evaluate import CheckpointError

    try:
        train(
            cfg,
            log_dir,
            resume=not args.no_resume,
            max_iterations=args.iterations,
            wall_budget_s=args.budget,
            respot=args.respot,
        )
    except CheckpointError as exc:  # the run folder's model_latest.pt, truncated or empty
        print(f"train: cannot resume: {exc} (--no-resume starts afresh)", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # the runner has written its checkpoint on the way out
        print(f"train: interrupted; checkpoints in {log_dir} (the same command resumes)", file=sys.stderr)
        return 130
    if os.environ.get("RANK", "0") == "0":  # under torchrun: rank 0 wrote them
        print(f"checkpoints and logs in {log_dir}")
    return 0


def evaluate_main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="evaluate", description="Evaluate a checkpoint with the assist off.")
    parser.add_argument("checkpoint")
    parser.add_argument("--episodes", type=positive_int, default=200)
    parser.add_argument("--seed", type=int, default=12345)
    parser.add_argument("--assist", action="store_true", help="keep the checkpoint's current assist on")
    parser.add_argument("--json", help="write the result here")
    args = parser.parse_args(argv)
    from .evaluate import CheckpointError, evaluate_checkpoint

    try:
        result = evaluate_checkpoint(args.checkpoint, episodes=args.episodes, seed=args.seed, assist=args.assist)
    except CheckpointError as exc:
        print(f"evaluate: {exc}", file=sys.stderr)
        return 2
    print(json.dumps(result, indent=2))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(result, f, indent=2)
    return 0


def compare_main(argv=None) -> int:
    """EFGCL vs the baseline over seeds: the study config/studies/jump.yaml with the task, seeds and budget
    of the command line (its spec is written to OUT/study.yaml), run on Ray and reported."""
    parser = argparse.ArgumentParser(prog="compare_methods", description="Train seeds of EFGCL and the baseline, plot.")
    parser.add_argument("--task", default="jump")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--budget", type=float, default=900.0, help="wall seconds per run")
    parser.add_argument("--iterations", type=int, default=300)
    parser.add_argument("--out", default=None, help="folder for runs and plots (default runs/compare_TASK)")
    parser.add_argument("--jobs", type=int, default=2, help="runs at a time (one CPU each)")
    parser.add_argument("--plot-only", action="store_true", help="evaluate and report what exists; train nothing")
    args = parser.parse_args(argv)
    from pathlib import Path

    import yaml

    from .config import repo_root
    from .study import main as study_main

    spec = yaml.safe_load((repo_root() / "config" / "studies" / "jump.yaml").read_text())
    out = Path(args.out or f"runs/compare_{args.task}")
    spec.update(task=args.task, out=str(out), seeds=args.seeds, iterations=args.iterations, budget_s=args.budget)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "study.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    return study_main([str(path), "--jobs", str(args.jobs)] + (["--report-only"] if args.plot_only else []))


def distill_main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="distill", description="Distil a teacher into a proprioceptive student and export it."
    )
    parser.add_argument("teacher", help="teacher checkpoint (model_*.pt)")
    parser.add_argument(
        "--out", help="TorchScript artifact to write (default policies/TASK_student.pt, the teacher's task)"
    )
    parser.add_argument(
        "--force", action="store_true", help="replace an existing student (and its .onnx, .pt2, .json, .pairs.npz)"
    )
    parser.add_argument("--config", help="a YAML of DistillConfig fields (distill.py; unknown keys are an error)")
    parser.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="a DistillConfig field, e.g. iterations=150"
    )
    # shortcuts for the common fields; their defaults are DistillConfig's
    for flag, field in (
        ("--iterations", "iterations"),
        ("--history", "history"),
        ("--envs", "num_envs"),
        ("--seed", "seed"),
        ("--eval-episodes", "final_episodes"),
    ):
        parser.add_argument(flag, dest=field, type=int, default=None, help=f"DistillConfig.{field}")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--work-dir", default=None, help="logs and intermediate student (default runs/distill_TASK)")
    parser.add_argument(
        "--gaps", metavar="FILE", help=GAPS_HELP.replace("the randomisation", "the DAgger randomisation")
    )
    args = parser.parse_args(argv)
    import dataclasses

    import yaml

    from .distill import distill_and_export, distill_config_from, transfer_randomization

    values = yaml.safe_load(open(args.config)) if args.config else {}
    if args.gaps:  # over the config's randomisation (default: transfer_randomization); --set still wins
        try:
            from .evaluate import CheckpointError, read_checkpoint

            try:  # the DAgger env's actuators are the teacher's (a checkpoint that does not read is said below)
                actuator = read_checkpoint(args.teacher)["config"]["env"].get("actuator", "position")
            except CheckpointError:
                actuator = "position"
            base = values.get("randomization") or dataclasses.asdict(transfer_randomization())
            values["randomization"] = {**base, **gap_randomization(args.gaps, actuator)}
        except ValueError as exc:
            parser.error(str(exc))
    for field in ("iterations", "history", "num_envs", "seed", "final_episodes"):
        if getattr(args, field) is not None:
            values[field] = getattr(args, field)
    for item in args.set:
        key, sep, value = item.partition("=")
        if not sep:
            parser.error(f"--set {item!r} is not KEY=VALUE")
        values[key] = yaml.safe_load(value)
    try:
        cfg = distill_config_from(values or {})
    except ValueError as exc:
        parser.error(str(exc))
    from efgcl_interface.outputs import OutputRefused, check_output

    from .config import check_config
    from .evaluate import CheckpointError, read_checkpoint

    try:
        teacher_cfg = read_checkpoint(args.teacher)["config"]
        task = teacher_cfg["task"]
        # the DAgger env is the teacher's with this randomisation: its actuators must model what it draws
        check_config(
            {**teacher_cfg, "env": {**teacher_cfg["env"], "randomization": dataclasses.asdict(cfg.randomization)}}
        )
        out = Path(args.out or f"policies/{task}_student.pt")
        if out.suffix != ".pt":
            raise OutputRefused(f"--out {out}: a TorchScript student's file name ends in .pt")
        # the student and the files written beside it
        for path in (
            out,
            out.with_suffix(".onnx"),
            out.with_suffix(".pt2"),
            out.with_suffix(".json"),
            out.with_suffix(".pairs.npz"),
        ):
            check_output(path, [args.teacher], args.force)
    except (CheckpointError, OutputRefused, ValueError) as exc:
        print(f"distill: {exc}", file=sys.stderr)
        return 2
    distill_and_export(args.teacher, str(out), cfg, args.work_dir, args.threads)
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
