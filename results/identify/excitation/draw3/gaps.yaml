# identify: a campaign gap file over the identified terms' 95 % intervals and the intervals the recordings
# leave the terms they do not tell (campaign --gaps)
driver:
  command_latency:
  - 0.015
  - 0.017
  friction_scale:
  - 0.9623597521240126
  - 1.224834505605986
  joint_friction_scale:
  - 1.7561951553980617
  - 2.3666725440694463
  mass_scale:
  - 1.0069537610246995
  - 1.1068552365177926
  motor_no_load_speed:
  - 31.94949622848536
  - 34.560509060709826
  motor_strength:
  - 0.784410118154834
  - 0.7925001606208399
  payload_mass:
  - 0.0
  - 1.3255318738291826
  rotor_inertia_scale:
  - 0.5748952559197084
  - 0.8324557940032801
