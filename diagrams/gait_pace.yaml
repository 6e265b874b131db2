# Acceptance: pace at 0.5 m/s.
# Stand 0.5 s, switch to the gait at its next phase-consistent instant, ramp the command
# up over 1 s from t = 1 s, then hold it for 5 s.
name: gait_pace
description: "pace at 0.5 m/s (command timeline, 7 s)."
reference: !CommandTimelineParams
  duration: 7.0
  steps:
    - {t: 0.0, gait: stand}
    - {t: 0.5, gait: pace}
    - {t: 1.0, v_x: 0.5, v_y: 0.0, yaw_rate: 0.0, ramp: 1.0}
# Dynamic gaits: height weighted over attitude (as in MIT's weights);
# docs/scenarios.md, "Weights for dynamic gaits".
# mu: the ground's 0.5 (the other gait files inscribe the MPC's world-aligned pyramid in
# the cone, 0.35): the pace holds its roll with lateral pushes up to mu f_z, and heads along
# x here, where the pyramid and the cone agree on the lateral push. At 0.35 Go1 falls.
mpc:
  mu: 0.5
  w_p: [40.0, 40.0, 1000.0]
  w_pdot: [2.0, 2.0, 10.0]
  w_theta: [20.0, 20.0, 100.0]
