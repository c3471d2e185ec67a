"""MuJoCo demo of KLEIYN: stand, a jump under the assist force alone, and the
trained Jump teacher (assist off) at several target heights.

Prints the metrics of each phase and saves a picture (a snapshot strip and the
centre-of-mass height over time) under out/demo/.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

# offscreen rendering needs the GL backend chosen before MuJoCo is imported
os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import torch

from efgcl_interface.success import tilt as tilt_of

from .config import repo_root
from .env import EnvConfig, KleiynEnv

TARGETS = (0.15, 0.25, 0.35)


def _render_frames(env: KleiynEnv, sim: int, renderer, camera) -> np.ndarray:
    import mujoco

    data = env.batch.get_data(sim)
    model = env.batch.get_model(sim)
    mujoco.mj_forward(model, data)
    camera.lookat[:] = [data.qpos[0] - 0.19, data.qpos[1], 0.35]
    renderer.update_scene(data, camera)
    return renderer.render()


def run_episode(env: KleiynEnv, policy, steps: int, renderer=None, camera=None, frame_every: int = 10):
    """Roll all envs for `steps` control steps; CoM height traces and frames of env 0."""
    heights, frames = [], []
    obs = env.get_observations()
    with torch.inference_mode():
        for k in range(steps):
            action = policy(obs) if policy is not None else torch.zeros(env.num_envs, env.num_actions)
            obs, _, _, _ = env.step(action)
            heights.append(env.height().copy())
            if renderer is not None and k % frame_every == frame_every - 1:
                frames.append(_render_frames(env, 0, renderer, camera))
    return np.array(heights), frames


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="demo", description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="jump")
    parser.add_argument("--teacher", default=None, help="teacher checkpoint (default policies/jump_teacher.pt)")
    parser.add_argument("--out", default=None, help="output folder (default out/demo)")
    args = parser.parse_args(argv)
    if args.task != "jump":
        print(f"the MuJoCo demo covers jump only so far; {args.task!r} has no trained policy yet")
        return 2
    torch.set_num_threads(1)
    root = repo_root()
    out = Path(args.out or root / "out" / "demo")
    out.mkdir(parents=True, exist_ok=True)
    renderer = camera = None
    try:
        import mujoco

        probe = KleiynEnv(EnvConfig(num_envs=1, truncate_first_episode=False))
        renderer = mujoco.Renderer(probe.model, 240, 320)
        camera = mujoco.MjvCamera()
        camera.distance, camera.azimuth, camera.elevation = 1.2, 90.0, -5.0
    except Exception as exc:  # no OpenGL: the demo still prints and plots
        print(f"(no offscreen rendering: {exc}; plotting only)")

    def make_env(assist: bool) -> KleiynEnv:
        env = KleiynEnv(EnvConfig(num_envs=len(TARGETS), seed=7, assist_enabled=assist, truncate_first_episode=False))
        env.set_commands(TARGETS)
        return env

    # 1. stand under PD at the default pose
    env = make_env(assist=False)
    h_stand, _ = run_episode(env, None, 50)
    tilt = np.degrees(tilt_of(env.qpos[0, 3:7]))
    print(
        f"[stand]  1.0 s under PD: CoM {env.standing_com_height:.3f} m, drift {np.abs(h_stand[:, 0]).max():.3f} m, "
        f"tilt {tilt:.1f} deg"
    )

    # 2. the assist force alone (alpha = 1), the policy holding the default pose
    env = make_env(assist=True)
    env.set_alpha(1.0)
    h_assist, frames_assist = run_episode(env, None, env.max_episode_length - 1, renderer, camera)
    for i, target in enumerate(TARGETS):
        print(
            f"[assist] f_jump({target:.2f} m) for 0.1 s, no policy: apex {env.h_max_air[i]:.3f} m, "
            f"flight {env.flight_time[i]:.2f} s"
        )

    # 3. the trained teacher, assist off
    teacher = Path(args.teacher or root / "policies" / "jump_teacher.pt")
    h_policy, frames_policy = None, []
    if teacher.exists():
        from .evaluate import load_teacher

        env, policy, _ = load_teacher(str(teacher), len(TARGETS), seed=7)
        env.set_commands(TARGETS)
        h_policy, frames_policy = run_episode(env, policy, env.max_episode_length - 1, renderer, camera)
        up = tilt_of(env.qpos[:, 3:7]) < env.success_test.upright_tilt
        for i, target in enumerate(TARGETS):
            ok = env.success_test.judge(
                target, env.h_max_air[i], env.height()[i], tilt_of(env.qpos[i, 3:7]), env.flight_time[i]
            )
            print(
                f"[policy] target {target:.2f} m: apex {env.h_max_air[i]:.3f} m (error {env.h_max_air[i] - target:+.3f}), "
                f"flight {env.flight_time[i]:.2f} s, landed {'upright' if up[i] else 'NOT upright'}, "
                f"{'success' if ok else 'failure'}"
            )
    else:
        print(f"[policy] no trained teacher at {teacher}: train one with `train --task jump`")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = 1 + bool(frames_assist) + bool(frames_policy)
    fig = plt.figure(figsize=(12, 3.2 * rows))
    ax = fig.add_subplot(rows, 1, 1)
    t = np.arange(1, len(h_assist) + 1) * env.control_dt
    ax.axvspan(1.0, 1.1, color="orange", alpha=0.3, label="assist window")
    for i, target in enumerate(TARGETS):
        ax.plot(t, h_assist[:, i], "--", color=f"C{i}", label=f"assist only, target {target} m")
        if h_policy is not None:
            ax.plot(t, h_policy[:, i], "-", color=f"C{i}", label=f"policy, target {target} m")
        ax.axhline(target, color=f"C{i}", lw=0.5)
    ax.set_xlabel("time since reset [s]")
    ax.set_ylabel("CoM height rise h [m]")
    ax.legend(fontsize=7, ncol=2)
    row = 2
    for name, frames in (
        ("assist only (target 0.15 m)", frames_assist),
        ("policy, assist off (target 0.15 m)", frames_policy),
    ):
        if frames:
            axf = fig.add_subplot(rows, 1, row)
            axf.imshow(np.concatenate(frames[:10], axis=1))
            axf.set_title(name + ", every 0.2 s")
            axf.axis("off")
            row += 1
    fig.tight_layout()
    path = out / f"demo_{args.task}.png"
    fig.savefig(path, dpi=80)
    print(f"picture: {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
