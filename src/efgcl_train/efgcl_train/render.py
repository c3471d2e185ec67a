"""Offscreen renders of a learned motion: an animated GIF of one episode and a
snapshot strip (PNG) of its flight phase. The teacher acts with the assist off.

``render policies/backflip_teacher.pt --out results/renders/backflip`` writes
backflip.gif and backflip_strip.png.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

# offscreen rendering needs the GL backend chosen before MuJoCo is imported
os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import torch

from .evaluate import load_teacher
from .figures import save_figure

# side view for motions about the pitch axis, front view for roll
AZIMUTH = {"jump": 90.0, "backflip": 90.0, "lateral_flip": 180.0}
DEFAULT_COMMAND = {"jump": 0.30}


def record(checkpoint: str, command=None, seed: int = 3, height: int = 240, width: int = 320, every: int = 2):
    """One assist-off episode of env 0: frames every `every` control steps, and when its feet were off the ground."""
    import mujoco

    env, policy, _ = load_teacher(checkpoint, 1, seed)
    task = env.task.name
    command = DEFAULT_COMMAND.get(task) if command is None else command
    env.reset()
    if command is not None:
        env.set_commands(command)
    renderer = mujoco.Renderer(env.model, height, width)
    camera = mujoco.MjvCamera()
    camera.distance, camera.azimuth, camera.elevation = 1.6, AZIMUTH.get(task, 90.0), -8.0
    frames, times, airborne = [], [], []
    obs = env.get_observations()
    flight = 0.0
    with torch.inference_mode():
        for k in range(env.max_episode_length):
            obs, _, dones, _ = env.step(policy(obs))
            if bool(dones[0]):  # the env has reset it: its stats are in pop_completed()
                break
            airborne.append(env.flight_time[0] > flight)
            flight = env.flight_time[0]
            if k % every == 0:
                data, model = env.batch.get_data(0), env.batch.get_model(0)
                mujoco.mj_forward(model, data)
                camera.lookat[:] = [data.qpos[0], data.qpos[1], 0.35]
                renderer.update_scene(data, camera)
                frames.append(renderer.render().copy())
                times.append((k + 1) * env.control_dt)
    renderer.close()
    stats = env.pop_completed()
    if not len(stats.get("x", [])):
        raise RuntimeError(f"{checkpoint}: the episode did not end within {env.max_episode_length} steps")
    return {
        "task": task,
        "frames": frames,
        "times": np.array(times),
        "airborne": np.array(airborne),
        "control_dt": env.control_dt,
        "command": command,
        "x": float(stats["x"][0]),
        "success": bool(stats["success"][0]),
        "fell": bool(stats["terminated"][0]),
    }


def save_gif(frames, path: Path, fps: float) -> None:
    from PIL import Image

    images = [Image.fromarray(f).quantize(colors=128, method=Image.Quantize.MEDIANCUT) for f in frames]
    images[0].save(
        path, save_all=True, append_images=images[1:], duration=int(round(1000 / fps)), loop=0, optimize=True
    )


def save_strip(rec, path: Path, count: int = 8) -> None:
    """`count` frames spread from shortly before take-off to shortly after landing, labelled with their time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    air = np.nonzero(rec["airborne"])[0]
    t_air = (air + 1) * rec["control_dt"]
    start = (t_air[0] - 0.2) if len(air) else rec["times"][0]
    end = (t_air[-1] + 0.3) if len(air) else rec["times"][-1]
    wanted = np.linspace(start, end, count)
    idx = [int(np.argmin(np.abs(rec["times"] - t))) for t in wanted]
    fig, axes = plt.subplots(1, count, figsize=(2.2 * count, 2.0))
    for ax, i in zip(axes, idx):
        ax.imshow(rec["frames"][i])
        ax.set_title(f"t = {rec['times'][i]:.2f} s", fontsize=8)
        ax.axis("off")
    cmd = "" if rec["command"] is None else f", command {rec['command']}"
    title = (
        f"{rec['task']} (teacher, assist off{cmd}): task variable {rec['x']:.2f}, "
        f"{'success' if rec['success'] else 'failure'}"
    )
    save_figure(fig, path, 80, title)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="render", description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint", help="teacher checkpoint")
    parser.add_argument("--out", required=True, help="output prefix: writes PREFIX.gif and PREFIX_strip.png")
    parser.add_argument("--command", type=float, default=None)
    parser.add_argument("--seed", type=int, default=3)
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    rec = record(args.checkpoint, args.command, args.seed)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    every_s = rec["times"][1] - rec["times"][0]
    save_gif(rec["frames"], out.with_suffix(".gif"), fps=1.0 / every_s)
    save_strip(rec, out.parent / f"{out.name}_strip.png")
    print(
        f"{rec['task']}: {len(rec['frames'])} frames, task variable {rec['x']:.3f}, success {rec['success']}, "
        f"fell {rec['fell']} -> {out}.gif, {out}_strip.png"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
