# Solo12 of the Open Dynamic Robot Initiative (example-robot-data 6.0.0, solo_description):
# 2.5 kg, 0.16 m thigh and shank, knees backward in front and forward behind. The URDF's
# effort limits (1000) are placeholders: the motors give ~2.7 N m through their 9:1 belts.
# Install the real robots' files with pip install -e '.[robots]'.
name: solo12
description: "Solo12 (ODRI; 2.5 kg; 0.16 m thigh and shank; knees X-shaped)."
urdf: example-robot-data:robots/solo_description/robots/solo12.urdf
base_body: base_link
legs:
  FL: {joints: [FL_HAA, FL_HFE, FL_KFE], foot_frame: FL_FOOT, knee: backward}
  FR: {joints: [FR_HAA, FR_HFE, FR_KFE], foot_frame: FR_FOOT, knee: backward}
  RL: {joints: [HL_HAA, HL_HFE, HL_KFE], foot_frame: HL_FOOT, knee: forward}
  RR: {joints: [HR_HAA, HR_HFE, HR_KFE], foot_frame: HR_FOOT, knee: forward}
# The foot mesh is a 16 mm ball around the foot frame.
foot_radius: 0.016
# The SRDF's "straight_standing" pose.
stance:
  joint_angles:
    FL: [0.0, 0.8, -1.6]
    FR: [0.0, 0.8, -1.6]
    RL: [0.0, -0.8, 1.6]
    RR: [0.0, -0.8, 1.6]
actuators:
  effort_limits: [2.7, 2.7, 2.7]
  # T-Motor Antigravity 4004 rotor through a 9:1 belt drive.
  rotor_inertia: 6.0e-6
  gear_ratio: 9.0
# The bounds of the URDF's base collision mesh.
base_box: [0.448, 0.219, 0.053]
base_box_center: [0.0, 0.0, 0.0015]
defaults:
  mpc:
    inertia_source: composite
    f_max: 30.0
    f_min: 0.2
    # The force weight scaled with 1/mass^2 (the state error's weights as the paper's).
    w_f: [2.8e-3, 2.8e-3, 2.8e-3]
  torque:
    # Heavy legs: the joints also hold the legs' own links against gravity (-J^T f
    # balances only the ground's force on the foot).
    gravity_compensation: true
    kd_stance: [0.05, 0.05, 0.05]
    kp_swing: [3.0, 3.0, 3.0]
    kd_swing: [0.1, 0.1, 0.1]
    kp_cartesian: [150.0, 150.0, 150.0]
    kd_cartesian: [3.0, 3.0, 3.0]
    safe_damping: 0.1
  gait: {period: 0.4, swing_height: 0.05}
  foothold: {max_step: 0.15}
  references:
    all: {base_height: 0.239}
    trot_straight: {cruise_speed: 0.3, acceleration: 0.3}
    stand_attitude: {roll_amplitude: 0.2617993877991494, pitch_amplitude: 0.2617993877991494,
                     yaw_amplitude: 0.3141592653589793}
    trot_circle_attitude: {radius: 0.6, speed: 0.25, roll_amplitude: 0.19634954084936207,
                           pitch_amplitude: 0.19634954084936207}
