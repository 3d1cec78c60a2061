# Sec. 4.3.6: extract joint 6's friction model (Eq. 4.3) from its Friedland-Park
# estimates recorded during the light-payload task; error by Eq. 4.4.
name: friction-extraction
description: "fit Eq. 4.3 for joint 6 to the estimator's record of the light-payload task"
commands_from: light-payload   # the same operator commands
study: "Sec. 4.3.6"
analysis: friction_extraction
thesis_result: friction-extraction
friction_extraction: {joint: 6}
diagram:
  payload: light
  gains: auto
  start_pose: A
  log_period_s: 0.002
segment_targets:
  - {target: light_all, segments: [A-B, B-C, C-D, D-E, E-F]}
variants:
  - {name: compensated, description: "friction compensation on (estimators running)"}
