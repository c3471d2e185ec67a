"""EFGCL training: batched MuJoCo env, tasks, assist forces, curriculum, PPO."""
