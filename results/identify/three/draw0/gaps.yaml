# identify: a campaign gap file over the identified terms' 95 % intervals and the intervals the recordings
# leave the terms they do not tell (campaign --gaps)
sim_bridge:
  command_latency:
  - 0.013000000000000001
  - 0.015
  friction_scale:
  - 0.9693662202656198
  - 1.0800449974071633
  joint_friction_scale:
  - 0.0
  - 5.080191489660548
  mass_scale:
  - 0.8078401976765613
  - 0.9308184340419121
  motor_no_load_speed:
  - 44.54105162451764
  - 48.22955525905479
  motor_strength:
  - 0.8675495038192812
  - 0.876795923891785
  payload_mass:
  - 0.0
  - 1.653369934364499
  rotor_inertia_scale:
  - 0.6593716288404811
  - 0.9105689621036327
