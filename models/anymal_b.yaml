# ANYbotics ANYmal B (example-robot-data 6.0.0, anymal_b_simple_description): 30.5 kg,
# ANYdrive series-elastic joints of 40 N m peak torque (the URDF's command_effort; its
# effort of 80 is not the drive's), knees backward in front and forward behind. The URDF
# has no actuators. Install the real robots' files with pip install -e '.[robots]'.
name: anymal_b
description: "ANYbotics ANYmal B (30.5 kg; 40 N m drives; knees X-shaped)."
urdf: example-robot-data:robots/anymal_b_simple_description/robots/anymal.urdf
base_body: base
# The URDF's IMU link: the simulated IMU sits there.
imu_frame: imu_link
legs:
  FL: {joints: [LF_HAA, LF_HFE, LF_KFE], foot_frame: LF_FOOT, foot_offset: [0, 0, 0.02325],
       knee: backward}
  FR: {joints: [RF_HAA, RF_HFE, RF_KFE], foot_frame: RF_FOOT, foot_offset: [0, 0, 0.02325],
       knee: backward}
  RL: {joints: [LH_HAA, LH_HFE, LH_KFE], foot_frame: LH_FOOT, foot_offset: [0, 0, 0.02325],
       knee: forward}
  RR: {joints: [RH_HAA, RH_HFE, RH_KFE], foot_frame: RH_FOOT, foot_offset: [0, 0, 0.02325],
       knee: forward}
# The URDF's foot collision sphere: 0.031 m, 23.25 mm above the foot frame.
foot_radius: 0.031
# The SRDF's "standing" pose.
stance:
  joint_angles:
    FL: [-0.1, 0.7, -1.0]
    FR: [0.1, 0.7, -1.0]
    RL: [-0.1, -0.7, 1.0]
    RR: [0.1, -0.7, 1.0]
actuators:
  effort_limits: [40.0, 40.0, 40.0]
  # ANYdrive: a ~50:1 gearbox (as ANYmal C's).
  rotor_inertia: 1.5e-5
  gear_ratio: 50.0
# The URDF's base collision box.
base_box: [0.531, 0.27, 0.24]
base_box_center: [0.0, 0.0, 0.08]
defaults:
  mpc:
    inertia_source: composite
    f_max: 360.0
    f_min: 2.5
    # The force weight scaled with 1/mass^2 (the state error's weights as the paper's).
    w_f: [1.8e-5, 1.8e-5, 1.8e-5]
  torque:
    # Heavy legs: the joints also hold the legs' own links against gravity (-J^T f
    # balances only the ground's force on the foot).
    gravity_compensation: true
    kd_stance: [3.0, 3.0, 3.0]
    kp_swing: [40.0, 40.0, 40.0]
    kd_swing: [1.5, 1.5, 1.5]
    kp_cartesian: [1200.0, 1200.0, 1200.0]
    kd_cartesian: [30.0, 30.0, 30.0]
    safe_damping: 3.0
  gait: {period: 0.5, swing_height: 0.08}
  foothold: {max_step: 0.3}
  references:
    all: {base_height: 0.488}
    trot_straight: {cruise_speed: 0.5}
    # pi/18 roll and pitch, pi/12 yaw (as ANYmal C's): at pi/12 roll and pitch it falls at
    # 30 s, in the mixed oscillation, under both MPCs.
    stand_attitude: {roll_amplitude: 0.17453292519943295, pitch_amplitude: 0.17453292519943295,
                     yaw_amplitude: 0.2617993877991494}
    trot_circle_attitude: {radius: 1.2, speed: 0.4, roll_amplitude: 0.19634954084936207,
                           pitch_amplitude: 0.19634954084936207}
