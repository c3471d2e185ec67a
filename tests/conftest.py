"""Shared test set-up: one torch thread (CI has 2 cores and runs DDS processes)."""
import os

# offscreen rendering (EGL, no display): MuJoCo reads this when it is first imported
os.environ.setdefault("MUJOCO_GL", "egl")

import torch

torch.set_num_threads(1)
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
