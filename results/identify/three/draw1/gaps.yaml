# identify: a campaign gap file over the identified terms' 95 % intervals and the intervals the recordings
# leave the terms they do not tell (campaign --gaps)
sim_bridge:
  command_latency:
  - 0.009000000000000001
  - 0.011
  friction_scale:
  - 0.6376865456524324
  - 0.7105262347070759
  joint_friction_scale:
  - 0.0
  - 3.1032721756693995
  mass_scale:
  - 0.8107592683418249
  - 0.9659626956727023
  motor_no_load_speed:
  - 56.92601427342763
  - 61.7192383860794
  motor_strength:
  - 0.894445909726593
  - 0.9039281320906348
  payload_mass:
  - 0.0
  - 2.211791290914281
  rotor_inertia_scale:
  - 1.1664360771620144
  - 1.6108427878603935
