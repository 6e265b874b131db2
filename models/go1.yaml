# Unitree Go1 (example-robot-data 6.0.0, go1_description): 13.1 kg, of which 5.2 kg in the
# trunk and ~2 kg per leg; 0.213 m thigh and calf. Install the real robots' files with
# pip install -e '.[robots]'.
name: go1
description: "Unitree Go1 (13.1 kg; 0.213 m thigh and calf; heavy legs)."
urdf: example-robot-data:robots/go1_description/urdf/go1.urdf
# The URDF's root link ("trunk" is welded to it at the identity).
base_body: base
# The URDF's IMU link: the simulated IMU sits there.
imu_frame: imu_link
legs:
  FL: {joints: [FL_hip_joint, FL_thigh_joint, FL_calf_joint], foot_frame: FL_foot}
  FR: {joints: [FR_hip_joint, FR_thigh_joint, FR_calf_joint], foot_frame: FR_foot}
  RL: {joints: [RL_hip_joint, RL_thigh_joint, RL_calf_joint], foot_frame: RL_foot}
  RR: {joints: [RR_hip_joint, RR_thigh_joint, RR_calf_joint], foot_frame: RR_foot}
foot_radius: 0.02
# The SRDF's "standing" pose (hip 0.8, knee -1.853) puts the feet 0.254 m below the hips.
stance: {hip_to_foot: 0.25}
# The URDF's transmissions give the actuators (23.7, 23.7, 35.55 N m); its rotors are
# welded links, so the reflected inertia of the 6.33:1 gearbox is added here.
actuators: {rotor_inertia: 0.000111842, gear_ratio: 6.33}
base_box: [0.3762, 0.0935, 0.114]
defaults:
  mpc:
    inertia_source: composite
    f_max: 160.0
  torque:
    # Heavy legs: the joints also hold the legs' own links against gravity (-J^T f
    # balances only the ground's force on the foot).
    gravity_compensation: true
    kd_stance: [1.0, 1.0, 1.0]
    kp_swing: [20.0, 20.0, 20.0]
    kd_swing: [1.0, 1.0, 1.0]
    kp_cartesian: [700.0, 700.0, 700.0]
    kd_cartesian: [15.0, 15.0, 15.0]
  gait: {period: 0.5, swing_height: 0.08}
  foothold: {max_step: 0.25}
  references:
    all: {base_height: 0.27}
    trot_straight: {cruise_speed: 0.5}
    stand_attitude: {roll_amplitude: 0.3141592653589793, pitch_amplitude: 0.3141592653589793,
                     yaw_amplitude: 0.3926990816987241}
    trot_circle_attitude: {speed: 0.4, roll_amplitude: 0.2617993877991494,
                           pitch_amplitude: 0.2617993877991494}
