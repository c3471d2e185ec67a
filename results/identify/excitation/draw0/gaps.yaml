# identify: a campaign gap file over the identified terms' 95 % intervals and the intervals the recordings
# leave the terms they do not tell (campaign --gaps)
driver:
  command_latency:
  - 0.013000000000000001
  - 0.015
  friction_scale:
  - 0.900035588751032
  - 1.1455068846465415
  joint_friction_scale:
  - 1.5938942402067777
  - 2.0910092859954386
  mass_scale:
  - 0.8436904299462651
  - 0.9263769361374911
  motor_no_load_speed:
  - 44.633028408688766
  - 48.31002857491766
  motor_strength:
  - 0.8670796025909568
  - 0.8762286152031411
  payload_mass:
  - 0.0
  - 1.0927997543794685
  rotor_inertia_scale:
  - 0.6296628215068105
  - 0.911746647467361
