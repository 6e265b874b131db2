# Smoke scenario: stand 0.5 s, then trot in place (period 0.5 s, duty 0.5) for 3.5 s.
name: trot_in_place
description: "Trot in place for 4 s, starting from a 0.5 s stand (smoke test)."
# The body reference of standing; the gait makes the robot trot in place.
reference: !StandParams
  duration: 4.0
gait:
  name: trot
  start_time: 0.5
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
