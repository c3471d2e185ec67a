# No reality gap: the nominal bridge (the campaign's >= 95 % no-gap check).
sim_bridge:
  mass_scale: 1.0
