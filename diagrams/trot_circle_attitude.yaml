# Sec. IV-D, Figs. 6-7: trot a circle of radius 1 m while following a periodic mixed roll and
# pitch oscillation (period 2 s, amplitude pi/10). The trot starts at 0.5 s.
name: trot_circle_attitude
description: "Sec. IV-D: trot a 1 m circle with mixed roll and pitch oscillations (period 2 s, pi/10)."
reference: !TrotCircleAttitudeParams {}
gait:
  name: trot
  start_time: 0.5
mpc:
  horizon: 10
  dt: 0.05
  # Per-variant weights over the shared ones above (Scenario.with_controller): each
  # variant's own set from `qmpc tune` with one budget for all three (3 trials
  # x 2 seeded perturbations, on its first 10 s;
  # docs/studies.md, The tuning study).
  variants:
    proposed:  # objective 0.123 (shared weights: 0.123)
      w_p: [40, 40, 100]
      w_pdot: [2, 2, 2]
      w_theta: [200, 200, 100]
      w_omega: [0.5, 0.5, 0.5]
    convex:  # objective 0.270 (shared weights: 57.198)
      w_p: [156.8, 156.8, 3767]
      w_pdot: [10.32, 10.32, 5.302]
      w_theta: [49.5, 49.5, 383.3]
      w_omega: [0.1541, 0.1541, 28.77]
    mit:  # objective 0.291 (shared weights: 0.990)
      w_p: [200, 200, 5000]
      w_pdot: [20, 20, 10]
      w_theta: [25, 25, 1000]
      w_omega: [0.001, 0.001, 30]
