# Sec. 4.3.4: repeatability, 25 random out-and-back moves from near point D of
# the heavy task, 3000 lb payload; mean departure 8.6 cm, peak 5 cm/s, 2 s settling.
name: repeatability
description: "25 seeded random out-and-back moves from near D (heavy task), 3000 lb payload"
study: "Sec. 4.3.4"
analysis: repeatability
thesis_result: repeatability
diagram:
  payload: heavy
  gains: auto
start_from: {scenario: heavy-payload, through_segment: C-D}
repeatability:
  count: 25
  mean_departure_m: 0.086
  peak_speed_m_s: 0.05
  settle_s: 2.0
  seed: 4304
segment_targets: []
variants:
  - {name: compensated, description: "friction compensation on"}
  - {name: no-friction-compensation, description: "the first 15 moves without friction compensation", friction_compensation: false, max_segments: 15}
  - {name: setpoint-weight-1, description: "the thesis design with KD1 = KD2 (Eq. 2.11's derivative set-point weight 1; Tables B.1/B.2 otherwise; not the thesis)", setpoint_weight: one}
