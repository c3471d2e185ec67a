"""Training configuration: a task's YAML (config/train/TASK.yaml: ``base: base.yaml`` and what the task
changes), merged over the shared base and checked against typed sections.

Every key a config may hold is declared here or in the dataclass it configures, with its default
(written once): the top level (``TopLevel``), ``env`` (the ``EnvConfig`` fields a run may set,
``env.randomization``: ``Randomization``, ``env.reward``: ``rewards.RewardWeights``), ``curriculum`` (``CurriculumSection``), ``early_stop``
(``EarlyStopSection``), ``assist`` (``assist.ASSIST_KEYS``; the values are checked against the task's
assist when it is built) and
``runner`` (rsl_rl's runner, actor, critic and algorithm settings: the keys of the task's YAML). A
misspelt key, in the YAML or in a ``--set`` override, is an error that lists the valid keys.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Dict

import yaml

from .assist import ASSIST_KEYS
from .env import EnvConfig, Randomization
from .rewards import RewardWeights


@dataclass
class TopLevel:
    task: str = "jump"
    method: str = "efgcl"  # efgcl | baseline
    seed: int = 0
    max_iterations: int = 300
    wall_budget_s: float = 900.0  # stop earlier when this much wall time has passed
    threads: int = 1  # torch and MuJoCo threads (1 leaves a core free on 2-core machines)


@dataclass
class CurriculumSection:
    """The paper's Algorithm 1 (``schedule: paper``) or the margin schedule."""

    zeta: float = 0.6
    eps: float = 0.01
    min_episodes: int = 64  # an iteration judges the success rate only over at least this many episodes
    schedule: str = "paper"  # paper | margin
    margin_gain: float = 4.0


@dataclass
class EarlyStopSection:
    """Stop once alpha is 0 and the training success rate was >= success_rate for `iterations` in a row."""

    success_rate: float = 0.8
    iterations: int = 10


# the EnvConfig fields a training config sets (task, seed, threads and the assist switch come from the top level)
ENV_KEYS = (
    "num_envs", "action_scale", "action_clip", "backend", "backend_device", "randomization", "reward",
    "actuator", "physics_rate_hz", "pd_rate_hz",
)  # fmt: skip
SECTIONS = ("env", "curriculum", "runner", "assist", "early_stop")
# keys rsl_rl writes into the runner section itself (so a saved run's config carries them)
RSL_RL_RUNNER_KEYS = ("multi_gpu",)


def repo_root() -> Path:
    """The workspace root: $EFGCL_ROOT (env.sh sets it), else the source tree."""
    if os.environ.get("EFGCL_ROOT"):
        return Path(os.environ["EFGCL_ROOT"])
    return Path(__file__).resolve().parents[3]


def config_path(path_or_task: str) -> Path:
    path = Path(path_or_task)
    if not path.exists():
        path = repo_root() / "config" / "train" / f"{path_or_task}.yaml"
    if not path.exists():
        raise FileNotFoundError(f"no training config {path_or_task!r} (looked for {path})")
    return path


def _merge(base: Dict, over: Dict) -> Dict:
    out = dict(base)
    for key, value in over.items():
        out[key] = _merge(out[key], value) if isinstance(value, dict) and isinstance(out.get(key), dict) else value
    return out


def read_yaml(path: Path, _chain=()) -> Dict:
    """A config file with its ``base:`` (a file beside it, itself possibly based on another) merged under it."""
    path = Path(path)
    if path.resolve() in _chain:
        raise ValueError(
            f"config {path}: its base: chain comes back to itself ({' -> '.join(p.name for p in _chain)} -> {path.name})"
        )
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise ValueError(f"config {path}: {exc.strerror or exc}") from None
    except yaml.YAMLError as exc:
        raise ValueError(
            f"config {path}: not valid YAML ({getattr(exc, 'problem', None) or type(exc).__name__})"
        ) from None
    if data is None:
        raise ValueError(f"config {path} is empty")
    if not isinstance(data, dict):
        raise ValueError(f"config {path}: a mapping of sections, not a {type(data).__name__}")
    base = data.pop("base", None)
    return _merge(read_yaml(path.parent / str(base), _chain + (path.resolve(),)), data) if base else data


# values, checked by type (a field's default's type) and by range or choice, once, here
CHOICES = {"method": ("efgcl", "baseline"), "schedule": ("paper", "margin"), "backend": ("cpu", "warp")}
RANGES = {
    "seed": (0, 2**32 - 1),
    "max_iterations": (1, 10**9),
    "wall_budget_s": (1e-3, 1e9),
    "threads": (1, 1024),
    "num_envs": (1, 10**7),
    "action_scale": (1e-6, 100.0),
    "action_clip": (1e-6, 1e6),
    "zeta": (1e-6, 1.0),
    "eps": (1e-9, 1.0),
    "min_episodes": (1, 10**9),
    "margin_gain": (1e-9, 1e9),
    "success_rate": (0.0, 1.0),
    "iterations": (1, 10**9),
}


def _check_values(where: str, values: Dict, defaults: Dict) -> None:
    for key, value in values.items():
        if key not in defaults:
            continue
        default, name = defaults[key], f"{where}{key}"
        if isinstance(default, bool):
            ok = isinstance(value, bool)
        elif isinstance(default, int):
            ok = isinstance(value, int) and not isinstance(value, bool)
        elif isinstance(default, float):
            ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
        elif isinstance(default, str):
            ok = isinstance(value, str)
        else:
            continue
        if not ok:
            kind = "finite number" if isinstance(default, float) else type(default).__name__
            raise ValueError(f"config {name}={value!r}: must be a {kind} (like {default!r})")
        if key in CHOICES and value not in CHOICES[key]:
            raise ValueError(f"config {name}={value!r}: one of {list(CHOICES[key])}")
        if key in RANGES and not RANGES[key][0] <= value <= RANGES[key][1]:
            raise ValueError(f"config {name}={value!r}: outside [{RANGES[key][0]}, {RANGES[key][1]}]")


def _check_randomization(values: Dict) -> None:
    """env.randomization by the contract's gap vocabulary (the physical ranges a campaign gap file is held to)."""
    from efgcl_interface import gaps
    from kleiyn_description import spec

    for key, value in values.items():
        name = f"config env.randomization.{key}={value!r}"
        try:
            if key in gaps.TRAINING_RANGES:
                gaps.check_gap_range(gaps.TRAINING_RANGES[key], value)
            elif key in gaps.TRAINING_SPREADS:
                gaps.check_gap_spread(gaps.TRAINING_SPREADS[key], value)
            elif key in ("kp", "kd"):
                lo, hi = gaps.check_gap_range("motor_strength", value)  # a gain scale: the same range
                if lo <= 0.0:
                    raise gaps.GapError("a gain scale must be > 0")
            elif key == "command_latency":
                gaps.check_gap_range("command_latency", value)
            elif key == "latency_steps":
                most = round(gaps.GAPS["command_latency"].high / spec.CONTROL_DT)
                if (
                    not isinstance(value, (list, tuple))
                    or len(value) != 2
                    or not all(isinstance(v, int) and not isinstance(v, bool) for v in value)
                    or not 0 <= value[0] <= value[1] <= most
                ):
                    raise gaps.GapError(f"needs [low, high] control periods, integers, 0 <= low <= high <= {most}")
        except gaps.GapError as exc:
            raise ValueError(f"{name}: {exc}") from None


def _unknown(where: str, keys, valid) -> None:
    bad = sorted(set(keys) - set(valid))
    if bad:
        raise ValueError(
            f"unknown config key{'s' if len(bad) > 1 else ''} {', '.join(where + k for k in bad)}; "
            f"valid {where or 'top-level '}keys: {sorted(valid)}"
        )


# runner keys whose values have a range beyond their kind (a save_interval of 0 divided by zero)
RUNNER_RANGES = {"save_interval": (1, 10**9), "num_steps_per_env": (1, 10**6), "learning_rate": (0.0, 1.0)}


def _same_kind(value: Any, like: Any) -> bool:
    """Whether a runner value has the kind of the task YAML's value it overrides (a number for a number, a list of
    the same kinds for a list, ...)."""
    if like is None:
        return True  # a key rsl_rl writes itself: not ours to judge
    if isinstance(like, bool):
        return isinstance(value, bool)
    if isinstance(like, int):
        return isinstance(value, int) and not isinstance(value, bool)
    if isinstance(like, float):
        return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    if isinstance(like, str):
        return isinstance(value, str)
    if isinstance(like, list):
        return isinstance(value, list) and all(_same_kind(v, like[0]) for v in value) if like else True
    return True


def _check_tree(where: str, value: Any, schema: Any) -> None:
    """`value` may hold only the keys `schema` (a dict from the base YAML) holds, recursively, each of the kind
    the YAML's own value has."""
    if isinstance(schema, dict) and isinstance(value, dict):
        _unknown(where, value, schema)
        for key, sub in value.items():
            _check_tree(f"{where}{key}.", sub, schema[key])
        return
    name = where.rstrip(".")
    if isinstance(schema, dict) or not _same_kind(value, schema):
        kind = "section" if isinstance(schema, dict) else type(schema).__name__
        raise ValueError(f"config {name}={value!r}: must be a {kind} (like {schema!r})")
    key = name.rsplit(".", 1)[-1]
    if key in RUNNER_RANGES and isinstance(value, (int, float)):
        lo, hi = RUNNER_RANGES[key]
        if not lo <= value <= hi or (key == "learning_rate" and value <= 0):
            raise ValueError(f"config {name}={value!r}: outside {'(' if key == 'learning_rate' else '['}{lo}, {hi}]")


def _check_actuators(env: Dict) -> None:
    """env.actuator, its rates and the terms only the driver actuators model, before an env is built."""
    from kleiyn_description import robot

    from .env import check_actuators

    rate = env["physics_rate_hz"] or 1.0 / robot.PHYSICS_DT
    if not (isinstance(rate, (int, float)) and math.isfinite(rate) and rate > 0):
        raise ValueError(f"config env.physics_rate_hz={env['physics_rate_hz']!r}: a rate in Hz (0: the model's)")
    # (factory.randomization_from does this too, but factory imports this module: no cycle)
    rand = {k: tuple(v) if isinstance(v, list) else v for k, v in (env.get("randomization") or {}).items()}
    cfg = EnvConfig(actuator=env["actuator"], pd_rate_hz=env["pd_rate_hz"], randomization=Randomization(**rand))
    check_actuators(cfg, 1.0 / rate, int(round(robot.CONTROL_DT * rate)))


def check_config(cfg: Dict) -> Dict:
    """Refuse unknown keys (listing the valid ones) and fill each section's defaults; returns cfg."""
    top = {f.name for f in dataclasses.fields(TopLevel)}
    _unknown("", cfg, top | set(SECTIONS))
    for f in dataclasses.fields(TopLevel):
        cfg.setdefault(f.name, f.default)
    _check_values("", cfg, {f.name: f.default for f in dataclasses.fields(TopLevel)})
    tasks = sorted(p.stem for p in (repo_root() / "config" / "train").glob("*.yaml") if p.stem != "base")
    if cfg["task"] not in tasks and not Path(cfg["task"]).exists():
        raise ValueError(f"config task={cfg['task']!r}: one of {tasks} (config/train/TASK.yaml)")
    env = cfg.setdefault("env", {})
    _unknown("env.", env, ENV_KEYS)
    defaults = {f.name: f.default for f in dataclasses.fields(EnvConfig) if f.name in ENV_KEYS}
    for key, value in defaults.items():
        if key not in ("randomization", "reward"):  # these two stay partial: their dataclasses hold the defaults
            env.setdefault(key, value)
    _check_values("env.", env, defaults)
    if env.get("randomization"):
        _unknown("env.randomization.", env["randomization"], [f.name for f in dataclasses.fields(Randomization)])
        _check_randomization(env["randomization"])
    _check_actuators(env)
    if env.get("reward"):
        _unknown("env.reward.", env["reward"], [f.name for f in dataclasses.fields(RewardWeights)])
        _check_values("env.reward.", env["reward"], dataclasses.asdict(RewardWeights()))
    cur = cfg.setdefault("curriculum", {})
    _unknown("curriculum.", cur, [f.name for f in dataclasses.fields(CurriculumSection)])
    for key, value in dataclasses.asdict(CurriculumSection()).items():
        cur.setdefault(key, value)
    _check_values("curriculum.", cur, dataclasses.asdict(CurriculumSection()))
    if cfg.get("early_stop"):
        _unknown("early_stop.", cfg["early_stop"], [f.name for f in dataclasses.fields(EarlyStopSection)])
        cfg["early_stop"] = {**dataclasses.asdict(EarlyStopSection()), **cfg["early_stop"]}
        _check_values("early_stop.", cfg["early_stop"], dataclasses.asdict(EarlyStopSection()))
    if cfg.get("assist"):  # the values are checked against the task's assist when it is built (task_for)
        _unknown("assist.", cfg["assist"], ASSIST_KEYS)
    _check_tree("runner.", cfg.get("runner", {}), _runner_schema(str(config_path(cfg["task"]))))
    return cfg


def _runner_schema(path: str) -> Dict:
    """The runner keys a task's YAML (with its base) allows, read once per version of the task file
    (check_config runs for every env and runner a process builds)."""
    return _runner_schema_of(path, Path(path).stat().st_mtime_ns)


@functools.lru_cache(maxsize=32)
def _runner_schema_of(path: str, mtime_ns: int) -> Dict:
    base = read_yaml(path).get("runner", {})
    base.update({key: None for key in RSL_RL_RUNNER_KEYS if key not in base})
    return base


def load_config(path_or_task: str) -> Dict:
    """A task's config (or a YAML file), checked, with the defaults filled in."""
    return check_config(read_yaml(config_path(path_or_task)))


def set_override(cfg: Dict, dotted: str) -> Dict:
    """Apply KEY.SUB=VALUE (VALUE parsed as YAML) and check the result: a misspelt path is an error."""
    key, sep, value = dotted.partition("=")
    if not sep or not key:
        raise ValueError(f"override {dotted!r} is not KEY=VALUE")
    node = cfg
    parts = key.split(".")
    for part in parts[:-1]:
        node = node.setdefault(part, {})
        if not isinstance(node, dict):
            raise ValueError(f"override {dotted!r}: {part} is not a section")
    node[parts[-1]] = yaml.safe_load(value)
    return check_config(cfg)
