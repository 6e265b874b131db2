# stand_attitude (Sec. IV-C, Fig. 5) compressed for `qmpc tune`: the same oscillations (roll,
# pitch, yaw, then mixed; pi/7, pi/7, pi/6, period 2.5 s) with half a period at full amplitude
# and 0.6 s ramps, 14 s instead of 33.5 s. The tuned sets are then run on the full experiment.
name: stand_attitude_short
description: "stand_attitude compressed for tuning: the same oscillations, half a period each at full amplitude (14 s)."
reference: !StandAttitudeParams {full_periods: 0.5, ramp_time: 0.6}
gait:
  name: stand
mpc:
  horizon: 10
  dt: 0.05
