# identify: a campaign gap file over the identified terms' 95 % intervals and the intervals the recordings
# leave the terms they do not tell (campaign --gaps)
sim_bridge:
  command_latency:
  - 0.005
  - 0.007
  friction_scale:
  - 0.7799461465771096
  - 0.8690391807988893
  joint_friction_scale:
  - 0.0
  - 3.239835602654626
  mass_scale:
  - 0.9441479243525295
  - 1.0981317752885564
  motor_no_load_speed:
  - 50.142755997199444
  - 54.306971772141424
  motor_strength:
  - 1.0985924809076788
  - 1.1101503359806373
  payload_mass:
  - 0.0
  - 2.1104152944644667
  rotor_inertia_scale:
  - 1.7329067492675594
  - 2.393144400660305
