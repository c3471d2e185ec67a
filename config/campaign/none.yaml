# No reality gap: the nominal bridge. Only the starting pose differs between trials (joints up to
# 0.05 rad off the keyframe, seeded), so that trials are not all the same deterministic run.
beyond_training: [initial_joint_offset]  # training starts standing; the bridge starts the stand-up
driver:
  initial_joint_offset: 0.05
