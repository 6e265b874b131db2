# The controller's modes on a time line: stand, lie down (a joint-space fold, the feet kept
# where they are), lie for a second, stand up (to the robot's nominal stance; locomotion by
# itself once up), then trot forward. Any robot: the poses and the joints' stiffness come
# from its own stance and effort limits.
name: lie_down_stand_up
description: "stand, lie down at 1 s, stand up at 3.5 s, trot forward at 0.3 m/s from 6 s (command timeline, 9 s)."
reference: !CommandTimelineParams
  duration: 9.0
  steps:
    - {t: 0.0, gait: stand}
    - {t: 5.8, gait: trot}
    - {t: 6.3, v_x: 0.3, ramp: 1.0}
modes:
  requests:
    - {at: 1.0, mode: lie_down}
    - {at: 3.5, mode: stand_up}
