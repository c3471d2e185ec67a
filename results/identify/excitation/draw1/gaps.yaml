# identify: a campaign gap file over the identified terms' 95 % intervals and the intervals the recordings
# leave the terms they do not tell (campaign --gaps)
driver:
  command_latency:
  - 0.009000000000000001
  - 0.011
  friction_scale:
  - 0.5881081940763242
  - 0.7485145653776042
  joint_friction_scale:
  - 1.1856482586381494
  - 1.5901015032771
  mass_scale:
  - 0.7991053938979064
  - 0.9617329009751067
  motor_no_load_speed:
  - 57.06757340571991
  - 61.83872166735068
  motor_strength:
  - 0.8939888040430684
  - 0.903405425446314
  payload_mass:
  - 0.5165604224081801
  - 2.516563721161199
  rotor_inertia_scale:
  - 1.1485090766416812
  - 1.6630444075725825
