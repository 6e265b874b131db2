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
