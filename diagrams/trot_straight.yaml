# Sec. IV-B, Fig. 4: trot 2 m forward, turn around clockwise, trot back, turn around
# counterclockwise. Reference defaults: 0.5 m/s cruise at 0.5 m/s^2, turns at 0.6 rad/s peak,
# 1 s settle and 1 s hold (24.5 s). The trot starts at 0.5 s, before the first acceleration.
name: trot_straight
description: "Sec. IV-B: trot 2 m forward, turn around, trot back, turn around (24.5 s, K = 5)."
reference: !TrotStraightParams {}
gait:
  name: trot
  start_time: 0.5
mpc:
  # Sec. IV-A: "set to 5 to achieve a better tracking performance" for this case.
  horizon: 5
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
