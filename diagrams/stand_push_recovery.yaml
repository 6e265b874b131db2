# Push recovery by stepping: a standing robot pushed forward at 1.2 s (20 N s over 0.1 s).
# Its capture point leaves the support polygon; it trots in place (zero velocity command)
# until it has come to rest, then stands again (drake_qmpc.core.push_recovery). A
# standing robot of the paper never steps: this one does.
name: stand_push_recovery
description: "stand, pushed forward with 20 N s at 1.2 s: steps to recover, then stands again (command timeline, 5 s)."
reference: !CommandTimelineParams
  duration: 5.0
  # A step starts 0.05 s after the recovery asks for it.
  switch_lead: 0.05
  steps:
    - {t: 0.0, gait: stand}
push_recovery:
  enabled: true
pushes:
  - {start: 1.2, duration: 0.1, force: [200.0, 0.0, 0.0]}
