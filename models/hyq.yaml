# IIT HyQ (example-robot-data 6.0.0, hyq_description, no sensors): 86.8 kg, of which
# 61 kg in the trunk and 6.4 kg per leg; 0.35 m upper and 0.346 m lower leg; hydraulic
# joints of 150 N m (the URDF's transmissions give the actuators), knees backward in front
# and forward behind. Install the real robots' files with pip install -e '.[robots]'.
name: hyq
description: "IIT HyQ (86.8 kg; hydraulic 150 N m joints; knees X-shaped)."
urdf: example-robot-data:robots/hyq_description/robots/hyq_no_sensors.urdf
# The URDF's root link ("trunk" is welded to it at the identity).
base_body: base_link
# The hind knees bend forward: their limits [0.35, 2.44] rad allow no other side.
legs:
  FL: {joints: [lf_haa_joint, lf_hfe_joint, lf_kfe_joint], foot_frame: lf_foot}
  FR: {joints: [rf_haa_joint, rf_hfe_joint, rf_kfe_joint], foot_frame: rf_foot}
  RL: {joints: [lh_haa_joint, lh_hfe_joint, lh_kfe_joint], foot_frame: lh_foot, knee: forward}
  RR: {joints: [rh_haa_joint, rh_hfe_joint, rh_kfe_joint], foot_frame: rh_foot, knee: forward}
# The URDF's foot collision sphere.
foot_radius: 0.02175
# The SRDF's "straight_standing" pose (its "standing" splays the HAA joints by -0.2 rad).
stance:
  joint_angles:
    FL: [0.0, 0.75, -1.5]
    FR: [0.0, 0.75, -1.5]
    RL: [0.0, -0.75, 1.5]
    RR: [0.0, -0.75, 1.5]
# The bounds of the URDF's trunk collision mesh.
base_box: [1.29, 0.595, 0.374]
base_box_center: [0.0, 0.0, 0.083]
defaults:
  mpc:
    inertia_source: composite
    f_max: 1000.0
    f_min: 6.0
    # The force weight scaled with 1/mass^2 (the state error's weights as the paper's).
    w_f: [2.3e-6, 2.3e-6, 2.3e-6]
  torque:
    # Heavy legs: the joints also hold the legs' own links against gravity (-J^T f
    # balances only the ground's force on the foot).
    gravity_compensation: true
    kd_stance: [4.0, 4.0, 4.0]
    kp_swing: [60.0, 60.0, 60.0]
    kd_swing: [2.0, 2.0, 2.0]
    # Heavy legs (6.4 kg): a stiff swing-foot impedance (at 2000 N/m the hind swing feet
    # lag their lift-off, press on the ground and it falls trotting).
    kp_cartesian: [4000.0, 4000.0, 4000.0]
    kd_cartesian: [100.0, 100.0, 100.0]
    safe_damping: 4.0
  # A high step: at 0.10 m the heavy hind swing feet scuff at lift-off and it falls.
  gait: {period: 0.5, swing_height: 0.15}
  foothold: {max_step: 0.35}
  references:
    all: {base_height: 0.611}
    trot_straight: {cruise_speed: 0.5}
    # pi/18 roll and pitch, pi/12 yaw (HyQ's HAA range is [-1.22, 0.44] rad).
    stand_attitude: {roll_amplitude: 0.17453292519943295, pitch_amplitude: 0.17453292519943295,
                     yaw_amplitude: 0.2617993877991494}
    trot_circle_attitude: {radius: 1.2, speed: 0.4, roll_amplitude: 0.19634954084936207,
                           pitch_amplitude: 0.19634954084936207}
