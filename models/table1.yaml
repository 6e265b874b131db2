# The paper's robot (Chi, Jiang, Zheng, Table I): a 12.4 kg base with principal inertia
# (0.067, 0.272, 0.324) kg m^2 and light legs (0.19 kg each), models/quadruped.urdf.
# Its defaults are the code's defaults: the values every other robot scales from.
name: table1
description: "The paper's robot (Table I): 12.4 kg base, 0.22 m thigh and calf, light legs."
urdf: quadruped.urdf
base_body: base
legs:
  FL: {joints: [FL_hip_abad, FL_hip_pitch, FL_knee], foot_frame: FL_calf, foot_offset: [0, 0, -0.22]}
  FR: {joints: [FR_hip_abad, FR_hip_pitch, FR_knee], foot_frame: FR_calf, foot_offset: [0, 0, -0.22]}
  RL: {joints: [RL_hip_abad, RL_hip_pitch, RL_knee], foot_frame: RL_calf, foot_offset: [0, 0, -0.22]}
  RR: {joints: [RR_hip_abad, RR_hip_pitch, RR_knee], foot_frame: RR_calf, foot_offset: [0, 0, -0.22]}
foot_radius: 0.02
# Feet 0.28 m straight below the hip-pitch joints: base at 0.30 m.
stance: {hip_to_foot: 0.28}
# The URDF has its actuators (33.5 N m, reflected rotor inertia 4.86e-3 kg m^2) and its
# contact spheres and body box with their contact properties.
replace_collision: false
defaults:
  mpc:
    # Table I's principal moments (the base's: the legs are light).
    inertia_source: table
    inertia: [0.067, 0.272, 0.324]
    # Table I's base mass (used when mpc_mass_from_plant is off).
    mass: 12.4
    f_min: 1.0
    f_max: 160.0
    w_p: [40.0, 40.0, 100.0]
    w_pdot: [2.0, 2.0, 2.0]
    w_theta: [200.0, 200.0, 100.0]
    w_omega: [0.5, 0.5, 0.5]
    w_f: [1.0e-4, 1.0e-4, 1.0e-4]
  torque:
    kp_stance: [0.0, 0.0, 0.0]
    kd_stance: [1.0, 1.0, 1.0]
    kp_swing: [10.0, 10.0, 10.0]
    kd_swing: [0.5, 0.5, 0.5]
    kp_cartesian: [500.0, 500.0, 500.0]
    kd_cartesian: [10.0, 10.0, 10.0]
    safe_damping: 1.0
    # The paper's massless legs: no leg gravity compensation.
    gravity_compensation: false
  gait:
    period: 0.5
    swing_height: 0.08
  foothold:
    max_step: 0.25
  references:
    all: {base_height: 0.30}
    trot_straight: {cruise_speed: 0.5, acceleration: 0.5, yaw_rate: 0.6, yaw_acceleration: 0.6}
    stand_attitude: {roll_amplitude: 0.4487989505128276, pitch_amplitude: 0.4487989505128276,
                     yaw_amplitude: 0.5235987755982988}
    trot_circle_attitude: {radius: 1.0, speed: 0.4, roll_amplitude: 0.3141592653589793,
                           pitch_amplitude: 0.3141592653589793}
