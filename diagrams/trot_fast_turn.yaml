# Fast turning: trot at 0.3 m/s turning at 2 rad/s, the yaw rate where the gyroscopic term
# w0^ I_0 w0 that the proposed model keeps (Eqs. (24)-(25)) grows.
name: trot_fast_turn
description: "trot at 0.3 m/s turning at 2 rad/s (command timeline, 7 s)."
reference: !CommandTimelineParams
  duration: 7.0
  steps:
    - {t: 0.0, gait: stand}
    - {t: 0.5, gait: trot}
    - {t: 1.0, v_x: 0.3, yaw_rate: 2.0, ramp: 1.0}
command_limits: {yaw_rate_max: 2.0}
