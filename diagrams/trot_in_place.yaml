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
