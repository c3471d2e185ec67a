# The closed loop's second fine-tune (results/closed_loop.md): identify's values as the centres, each range widened
# to at least the model error the first attempt showed (the MuJoCo replay of a PyBullet robot: its mass 2.9 % off,
# joint friction not identified), instead of identify's 95 % intervals alone.
sim_bridge:
  motor_strength: [0.86, 0.98]        # identified 0.921
  motor_no_load_speed: [32.0, 46.0]   # identified 38.5 rad/s
  mass_scale: [1.02, 1.16]            # identified total 19.5 kg = 1.084 x 18.0
  friction_scale: [0.70, 1.05]        # identified 0.87
  command_latency: [0.0, 0.02]        # identified 12 ms: 0 or 1 control period
