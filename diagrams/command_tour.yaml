# A tour of the gaits driven by a velocity command timeline. Each gait request
# takes effect at the current gait's next phase-consistent instant (the MPC sees it
# coming over its horizon); the commands ramp under the acceleration limits.
name: command_tour
description: "Stand, walk, trot forward, turn, side-step, bound, stop (command timeline, 18 s)."
reference: !CommandTimelineParams
  duration: 18.0
  steps:
    - {t: 0.0, gait: stand}
    - {t: 1.0, gait: walk, v_x: 0.2, ramp: 0.5}
    - {t: 4.0, gait: trot, v_x: 0.6, ramp: 1.0}
    - {t: 7.0, v_x: 0.4, yaw_rate: 0.8, ramp: 0.5}
    - {t: 9.5, v_y: 0.3, ramp: 0.5}
    - {t: 12.0, gait: bound, v_x: 0.6, ramp: 0.5}
    - {t: 15.0, gait: trot, ramp: 0.5}
    - {t: 16.5, gait: stand}
# Dynamic gaits: height weighted over attitude (as in MIT's weights);
# docs/scenarios.md, "Weights for dynamic gaits".
# mu: the MPC's friction pyramid is aligned with the world axes; 0.5 / sqrt(2) inscribes it
# in the ground's cone (mu 0.5), so that a bound heading diagonally does not slip.
mpc:
  mu: 0.35
  w_p: [40.0, 40.0, 1000.0]
  w_pdot: [2.0, 2.0, 10.0]
  w_theta: [20.0, 20.0, 100.0]
