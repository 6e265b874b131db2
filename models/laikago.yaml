# Unitree Laikago (example-robot-data 6.0.0, laikago_description): 25.4 kg, of which
# 13.7 kg in the trunk and ~2.9 kg per leg; 0.25 m thigh and calf. The URDF has no
# actuators (added here with its 20, 55, 55 N m effort limits) and no SRDF. Install the
# real robots' files with pip install -e '.[robots]'.
name: laikago
description: "Unitree Laikago (25.4 kg; 0.25 m thigh and calf)."
urdf: example-robot-data:robots/laikago_description/urdf/laikago.urdf
base_body: trunk
legs:
  FL: {joints: [FL_hip_joint, FL_thigh_joint, FL_calf_joint], foot_frame: FL_foot}
  FR: {joints: [FR_hip_joint, FR_thigh_joint, FR_calf_joint], foot_frame: FR_foot}
  RL: {joints: [RL_hip_joint, RL_thigh_joint, RL_calf_joint], foot_frame: RL_foot}
  RR: {joints: [RR_hip_joint, RR_thigh_joint, RR_calf_joint], foot_frame: RR_foot}
# The URDF's foot collision sphere.
foot_radius: 0.0265
# No SRDF: the feet 0.36 m below the hips (knee -1.7 rad).
stance: {hip_to_foot: 0.36}
# The reflected inertia of a 6.33:1 gearbox (A1's, its successor's) on the actuators the
# URDF lacks.
actuators: {rotor_inertia: 0.000111842, gear_ratio: 6.33}
# The URDF's trunk collision box.
base_box: [0.5616, 0.172, 0.1875]
base_box_center: [0.0, 0.0, 0.01675]
defaults:
  mpc:
    inertia_source: composite
    f_max: 300.0
    f_min: 2.0
    # The force weight scaled with 1/mass^2 (the state error's weights as the paper's).
    w_f: [2.7e-5, 2.7e-5, 2.7e-5]
  torque:
    # Heavy legs: the joints also hold the legs' own links against gravity (-J^T f
    # balances only the ground's force on the foot).
    gravity_compensation: true
    kd_stance: [2.0, 2.0, 2.0]
    kp_swing: [30.0, 30.0, 30.0]
    kd_swing: [1.5, 1.5, 1.5]
    kp_cartesian: [1000.0, 1000.0, 1000.0]
    kd_cartesian: [20.0, 20.0, 20.0]
    safe_damping: 2.0
  gait: {period: 0.5, swing_height: 0.08}
  foothold: {max_step: 0.25}
  references:
    all: {base_height: 0.3865}
    trot_straight: {cruise_speed: 0.5}
    stand_attitude: {roll_amplitude: 0.2617993877991494, pitch_amplitude: 0.2617993877991494,
                     yaw_amplitude: 0.3141592653589793}
    trot_circle_attitude: {radius: 1.0, speed: 0.4, roll_amplitude: 0.19634954084936207,
                           pitch_amplitude: 0.19634954084936207}
