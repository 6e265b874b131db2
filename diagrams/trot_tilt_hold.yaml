# A sustained tilt while trotting: trot forward at 0.3 m/s holding a 20 deg roll for 3 s,
# then a 20 deg pitch. The linearizations' inertia (full R_0 I_B R_0^T against yaw only)
# differs for as long as the tilt is held.
name: trot_tilt_hold
description: "trot at 0.3 m/s holding a 20 deg roll for 3 s, then a 20 deg pitch (command timeline, 12 s)."
reference: !CommandTimelineParams
  duration: 12.0
  steps:
    - {t: 0.0, gait: stand}
    - {t: 0.5, gait: trot}
    - {t: 1.0, v_x: 0.3, ramp: 1.0}
    - {t: 1.5, roll: 0.349, ramp: 1.0}
    - {t: 5.5, roll: 0.0, ramp: 1.0}
    - {t: 7.0, pitch: 0.349, ramp: 1.0}
    - {t: 11.0, pitch: 0.0, ramp: 0.8}
command_limits: {roll_max: 0.35, pitch_max: 0.35}
