# Sec. IV-C, Fig. 5: while standing, roll, pitch and yaw oscillations one after the other
# (+-pi/7, +-pi/7, +-pi/6), then a mixed oscillation of all three (33.5 s).
name: stand_attitude
description: "Sec. IV-C: attitude tracking while standing: roll, pitch, yaw, then mixed oscillations (33.5 s)."
reference: !StandAttitudeParams {}
gait:
  name: stand
mpc:
  horizon: 10
  dt: 0.05
  # Per-variant weights over the shared ones above (Scenario.with_controller). mit, until
  # its tuned set exists: MIT Cheetah-Software's own proportions (ConvexMPCLocomotion.cpp
  # Q = [0.25, 0.25, 10, 2, 2, 50, 0, 0, 0.3, 0.2, 0.2, 0.1] for rpy, p, omega, v) x 100,
  # with the shared force weight w_f (MIT's alpha 4e-5 x 100 = 4e-3 tracked worse here).
  variants:
    mit:
      w_theta: [25.0, 25.0, 1000.0]
      w_p: [200.0, 200.0, 5000.0]
      w_omega: [0.0, 0.0, 30.0]
      w_pdot: [20.0, 20.0, 10.0]
