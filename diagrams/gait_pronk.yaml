# Acceptance: pronk in place.
# Stand 0.5 s, switch to the gait at its next phase-consistent instant, ramp the command
# up over 1 s from t = 1 s (none here: in place), then hold it for 5 s.
name: gait_pronk
description: "pronk in place (command timeline, 7 s)."
reference: !CommandTimelineParams
  duration: 7.0
  steps:
    - {t: 0.0, gait: stand}
    - {t: 0.5, gait: pronk}
    - {t: 1.0, v_x: 0.0, v_y: 0.0, yaw_rate: 0.0, ramp: 1.0}
# Dynamic gaits: height weighted over attitude (as in MIT's weights);
# docs/scenarios.md, "Weights for dynamic gaits".
# mu: the MPC's friction pyramid is aligned with the world axes; 0.5 / sqrt(2) inscribes it
# in the ground's cone (mu 0.5), so that a bound heading diagonally does not slip.
mpc:
  mu: 0.35
  w_p: [40.0, 40.0, 1000.0]
  w_pdot: [2.0, 2.0, 10.0]
  w_theta: [20.0, 20.0, 100.0]
