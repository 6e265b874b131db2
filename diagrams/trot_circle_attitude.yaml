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
