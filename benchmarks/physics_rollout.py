"""Raw MuJoCo physics throughput of the KLEIYN model on this machine.

Prints physics steps/s for `mujoco.rollout` and `mujoco.batch.Batch.rollout`
(standing under PD with policy-like noisy targets, 2 threads), and a plain
single-MjData Python loop for reference. Not a test: numbers depend on the machine.
"""

import argparse
import time

import mujoco
import mujoco.batch
import mujoco.rollout
import numpy as np

from kleiyn_description import robot


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--nsim", type=int, default=512)
    p.add_argument("--nstep", type=int, default=200, help="physics steps per simulation")
    p.add_argument("--threads", type=int, default=2)
    args = p.parse_args()
    model = mujoco.MjModel.from_xml_path(str(robot.mjcf_path()))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    rng = np.random.default_rng(0)
    state_spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    x0 = np.zeros(mujoco.mj_stateSize(model, state_spec))
    mujoco.mj_getState(model, data, x0, state_spec)
    init = np.tile(x0, (args.nsim, 1))
    # policy-like: a new noisy target every 4 physics steps (50 Hz over 200 Hz)
    ctrl = robot.DEFAULT_POSE + 0.1 * rng.standard_normal((args.nsim, args.nstep // 4, 1, model.nu))
    ctrl = np.repeat(ctrl, 4, axis=2).reshape(args.nsim, args.nstep, model.nu)
    total = args.nsim * args.nstep

    datas = [mujoco.MjData(model) for _ in range(args.threads)]
    with mujoco.rollout.Rollout(nthread=args.threads) as r:
        r.rollout(model, datas, init, ctrl)  # warm-up
        t = time.perf_counter()
        r.rollout(model, datas, init, ctrl)
        dt = time.perf_counter() - t
    print(f"mujoco.rollout        nsim={args.nsim} threads={args.threads}: {total / dt:10.0f} physics steps/s")
    print(f"RESULT rollout_physics_steps_per_s={total / dt:.0f}")

    b = mujoco.batch.Batch(model, nsim=args.nsim, nthread=args.threads)
    b.reset(keyframe=0)
    b.rollout(args.nstep, control=ctrl)
    b.reset(keyframe=0)
    t = time.perf_counter()
    b.rollout(args.nstep, control=ctrl)
    dt = time.perf_counter() - t
    print(f"mujoco.batch.rollout  nsim={args.nsim} threads={args.threads}: {total / dt:10.0f} physics steps/s")
    print(f"RESULT batch_rollout_physics_steps_per_s={total / dt:.0f}")

    n = 2000
    t = time.perf_counter()
    for i in range(n):
        data.ctrl[:] = ctrl[0, i % args.nstep]
        mujoco.mj_step(model, data)
    dt = time.perf_counter() - t
    print(f"python loop, 1 MjData, 1 thread:         {n / dt:10.0f} physics steps/s")
    print(f"RESULT python_loop_physics_steps_per_s={n / dt:.0f}")


if __name__ == "__main__":
    main()
