# Where the linearizations differ most: a sustained tilt. Stand, lean to a 25 deg roll over
# 1 s and hold it 3 s, come back, then the same in pitch. The proposed model keeps the full
# I_0 = R_0 I_B R_0^T (Eq. (2)); the convex one only its yaw.
name: stand_tilt_hold
description: "stand, hold a 25 deg roll for 3 s, then a 25 deg pitch (command timeline, 12 s)."
reference: !CommandTimelineParams
  duration: 12.0
  steps:
    - {t: 0.0, gait: stand}
    - {t: 0.5, roll: 0.4363, ramp: 1.0}
    - {t: 4.5, roll: 0.0, ramp: 1.0}
    - {t: 6.5, pitch: 0.4363, ramp: 1.0}
    - {t: 10.5, pitch: 0.0, ramp: 1.0}
command_limits: {roll_max: 0.45, pitch_max: 0.45}
