sim_bridge:
  motor_no_load_speed: [30.0, 80.0]   # rad/s: the torque-speed line the Backflip fine-tune trained over
