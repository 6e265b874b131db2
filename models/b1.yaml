# Unitree B1 (example-robot-data 6.0.0, b1_description): 55.7 kg, of which 25 kg in the
# trunk and ~7.6 kg per leg; 0.35 m thigh and calf. The URDF's transmissions give the
# actuators (91, 93.3, 140 N m). Install the real robots' files with
# pip install -e '.[robots]'.
name: b1
description: "Unitree B1 (55.7 kg; 0.35 m thigh and calf; heavy legs)."
urdf: example-robot-data:robots/b1_description/urdf/b1.urdf
# The URDF's root link ("trunk" is welded to it at the identity).
base_body: base
# The URDF's IMU link: the simulated IMU sits there.
imu_frame: imu_link
legs:
  FL: {joints: [FL_hip_joint, FL_thigh_joint, FL_calf_joint], foot_frame: FL_foot}
  FR: {joints: [FR_hip_joint, FR_thigh_joint, FR_calf_joint], foot_frame: FR_foot}
  RL: {joints: [RL_hip_joint, RL_thigh_joint, RL_calf_joint], foot_frame: RL_foot}
  RR: {joints: [RR_hip_joint, RR_thigh_joint, RR_calf_joint], foot_frame: RR_foot}
# The URDF's foot collision sphere.
foot_radius: 0.04
# The SRDF's "standing" pose (the feet 0.488 m straight below the hips).
stance:
  joint_angles:
    FL: [0.0, 0.8, -1.6]
    FR: [0.0, 0.8, -1.6]
    RL: [0.0, 0.8, -1.6]
    RR: [0.0, 0.8, -1.6]
# The URDF's rotors are welded links; the reflected inertia of the gearbox is added here:
# the URDF's rotor inertia about its axis, through a ratio taken as Go1's 6.33:1 (Unitree
# publishes none for B1).
actuators: {rotor_inertia: 0.00091885, gear_ratio: 6.33}
# The URDF's trunk collision box.
base_box: [0.647, 0.3, 0.15]
defaults:
  mpc:
    inertia_source: composite
    f_max: 650.0
    f_min: 4.0
    # The force weight scaled with 1/mass^2 (the state error's weights as the paper's).
    w_f: [5.5e-6, 5.5e-6, 5.5e-6]
  torque:
    # Heavy legs: the joints also hold the legs' own links against gravity (-J^T f
    # balances only the ground's force on the foot).
    gravity_compensation: true
    kd_stance: [4.0, 4.0, 4.0]
    kp_swing: [60.0, 60.0, 60.0]
    kd_swing: [2.0, 2.0, 2.0]
    kp_cartesian: [2000.0, 2000.0, 2000.0]
    kd_cartesian: [50.0, 50.0, 50.0]
    safe_damping: 4.0
  gait: {period: 0.5, swing_height: 0.10}
  foothold: {max_step: 0.35}
  references:
    all: {base_height: 0.528}
    trot_straight: {cruise_speed: 0.5}
    stand_attitude: {roll_amplitude: 0.2617993877991494, pitch_amplitude: 0.2617993877991494,
                     yaw_amplitude: 0.3141592653589793}
    trot_circle_attitude: {radius: 1.2, speed: 0.4, roll_amplitude: 0.19634954084936207,
                           pitch_amplitude: 0.19634954084936207}
