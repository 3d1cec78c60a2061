# Sec. 4.3.3: resolution, a 1 cm square wave along Y at 0.15 Hz, light payload.
# Each edge of the square wave is a smooth 1 cm move (Sec. 4.2 assumption 3);
# the edge time is ours (the figure is lost): 1.0 s, 30 % of the half-period.
name: resolution
description: "1 cm square wave along Y at 0.15 Hz, 344 lb payload"
study: "Sec. 4.3.3"
analysis: resolution
thesis_result: resolution
resolution_axis: [0.0, 1.0, 0.0]
diagram:
  payload: light
  gains: auto
  start_pose: A
square_wave:
  axis: [0.0, 1.0, 0.0]
  amplitude_m: 0.01
  frequency_hz: 0.15
  cycles: 3
  transition_s: 1.0
segment_targets:
  - {target: resolution, segments: [edge-1, edge-2, edge-3, edge-4, edge-5, edge-6]}
variants:
  - {name: compensated, description: "friction compensation on"}
  - {name: no-friction-compensation, description: "torque loops and estimators off", friction_compensation: false}
  - {name: setpoint-weight-1, description: "the thesis design with KD1 = KD2 (Eq. 2.11's derivative set-point weight 1; Tables B.1/B.2 otherwise; not the thesis)", setpoint_weight: one}
