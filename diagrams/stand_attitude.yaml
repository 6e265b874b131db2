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
  # Per-variant weights over the shared ones above (Scenario.with_controller): each
  # variant's own set from `qmpc tune` with one budget for all three (6 trials
  # x 2 seeded perturbations, on docs/tuning/stand_attitude_short.yaml (14 s);
  # docs/studies.md, The tuning study).
  variants:
    proposed:  # objective 0.159 (shared weights: 0.290)
      w_p: [7156, 7156, 82.64]
      w_pdot: [90.91, 90.91, 4.41]
      w_theta: [187.1, 187.1, 5039]
      w_omega: [0.002266, 0.002266, 0.002727]
    convex:  # objective 0.219 (shared weights: 0.449)
      w_p: [7156, 7156, 82.64]
      w_pdot: [90.91, 90.91, 4.41]
      w_theta: [187.1, 187.1, 5039]
      w_omega: [0.002266, 0.002266, 0.002727]
    mit:  # objective 0.294 (shared weights: 0.621)
      w_p: [7156, 7156, 82.64]
      w_pdot: [90.91, 90.91, 4.41]
      w_theta: [187.1, 187.1, 5039]
      w_omega: [0.002266, 0.002266, 0.002727]
