# ANYbotics ANYmal C (example-robot-data 6.0.0, anymal_c_simple_description): 52 kg, 80 N m
# series-elastic drives, knees backward in front and forward behind. The URDF has no
# actuators (added with its 80 N m limits). Install the real robots' files with
# pip install -e '.[robots]'.
name: anymal_c
description: "ANYbotics ANYmal C (52 kg; 80 N m drives; knees X-shaped)."
urdf: example-robot-data:robots/anymal_c_simple_description/urdf/anymal.urdf
base_body: base
# The URDF's IMU link: the simulated IMU sits there.
imu_frame: imu_link
legs:
  FL: {joints: [LF_HAA, LF_HFE, LF_KFE], foot_frame: LF_FOOT, foot_offset: [0, 0, 0.0225],
       knee: backward}
  FR: {joints: [RF_HAA, RF_HFE, RF_KFE], foot_frame: RF_FOOT, foot_offset: [0, 0, 0.0225],
       knee: backward}
  RL: {joints: [LH_HAA, LH_HFE, LH_KFE], foot_frame: LH_FOOT, foot_offset: [0, 0, 0.0225],
       knee: forward}
  RR: {joints: [RH_HAA, RH_HFE, RH_KFE], foot_frame: RH_FOOT, foot_offset: [0, 0, 0.0225],
       knee: forward}
# The URDF's foot collision sphere: 0.03 m, 22.5 mm above the foot frame.
foot_radius: 0.03
# The SRDF's "standing" pose, ab/ad straight.
stance:
  joint_angles:
    FL: [0.0, 0.7, -1.0]
    FR: [0.0, 0.7, -1.0]
    RL: [0.0, -0.7, 1.0]
    RR: [0.0, -0.7, 1.0]
actuators:
  # ANYdrive: a ~50:1 gearbox; its reflected rotor inertia ~0.04 kg m^2.
  rotor_inertia: 1.5e-5
  gear_ratio: 50.0
# The URDF's base collision box.
base_box: [0.58, 0.14, 0.18]
defaults:
  mpc:
    inertia_source: composite
    f_max: 600.0
    f_min: 4.0
    # The force weight scaled with 1/mass^2 (the state error's weights as the paper's).
    w_f: [6.4e-6, 6.4e-6, 6.4e-6]
  torque:
    # Heavy legs: the joints also hold the legs' own links against gravity (-J^T f
    # balances only the ground's force on the foot).
    gravity_compensation: true
    kd_stance: [4.0, 4.0, 4.0]
    kp_swing: [60.0, 60.0, 60.0]
    kd_swing: [2.0, 2.0, 2.0]
    kp_cartesian: [1500.0, 1500.0, 1500.0]
    kd_cartesian: [40.0, 40.0, 40.0]
    safe_damping: 4.0
  gait: {period: 0.5, swing_height: 0.10}
  foothold: {max_step: 0.35}
  references:
    all: {base_height: 0.523}
    trot_straight: {cruise_speed: 0.5}
    # pi/18 roll and pitch, pi/12 yaw: at pi/12 roll the mixed oscillation drives the left
    # HAA joints into their -0.72 rad limit (ANYmal's HAA range is [-0.72, 0.49] rad).
    stand_attitude: {roll_amplitude: 0.17453292519943295, pitch_amplitude: 0.17453292519943295,
                     yaw_amplitude: 0.2617993877991494}
    trot_circle_attitude: {radius: 1.2, speed: 0.4, roll_amplitude: 0.19634954084936207,
                           pitch_amplitude: 0.19634954084936207}
