# Smoke scenario: stand still on four feet for 3 s.
name: stand
description: "Stand still on four feet for 3 s (smoke test)."
reference: !StandParams
  duration: 3.0
gait:
  name: stand
mpc:
  horizon: 10
  dt: 0.05
