# Sec. 4.3.5: the light-payload task on a moving deck (Tables 4.6-4.7).
name: ship-motion
description: "light-payload task with the worst-case ship motions, compensated and not"
commands_from: light-payload   # the same operator commands
study: "Sec. 4.3.5"
analysis: tracking
thesis_result: ship-motion
ship_motion: thesis
diagram:
  payload: light
  gains: auto
  start_pose: A
segment_targets:
  - {target: light_all, segments: [A-B, B-C, C-D, D-E, E-F]}
variants:
  - {name: compensated, description: "ship motion, compensated (Eq. 3.4)"}
  - {name: model-based, description: "the thesis design plus the model-based feed-forward (M q-ddot_d + C q-dot_d, deck rotation, (KD2 - KD1) velocity; not the thesis)", controller: model_based}
  - {name: uncompensated, description: "ship motion, gravity feed-forward only (Eq. 3.2)", ship_compensation: false}
  - {name: no-ship-motion, description: "fixed base", ship_motion: none}
  - {name: setpoint-weight-1, description: "the thesis design with KD1 = KD2 (Eq. 2.11's derivative set-point weight 1; Tables B.1/B.2 otherwise; not the thesis)", setpoint_weight: one}
