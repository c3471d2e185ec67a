# identify: a campaign gap file over the identified terms' 95 % intervals and the intervals the recordings
# leave the terms they do not tell (campaign --gaps)
sim_bridge:
  command_latency:
  - 0.020999999999999998
  - 0.023
  friction_scale:
  - 0.8828271873809269
  - 0.9838428624577068
  joint_friction_scale:
  - 0.0
  - 9.843345926731585
  mass_scale:
  - 1.0207772293831776
  - 1.1669980948278988
  motor_no_load_speed:
  - 42.85558240939866
  - 46.37689725141414
  motor_strength:
  - 1.0329557510616452
  - 1.0437073470195286
  payload_mass:
  - 0.0
  - 1.9287058058235285
  rotor_inertia_scale:
  - 1.512576532591708
  - 2.0889855409499702
