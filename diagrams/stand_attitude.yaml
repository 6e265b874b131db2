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
