# Joint PID gains of Eq. 2.11 (Kp, KI, KD1, KD2) and Eq. 2.12 limits, joints 1-6;
# units as Tables B.1-B.3 (N m/rad ...; per metre for joint 3).
# Written by `shipcrane gains tune` (shipcrane_drake/tuning/): NOT the thesis's gains and no default;
# a scenario runs them with `gains: file` and `gain_file:`. `tuning:` says what they were tuned on.
name: setpoint-weights-light
source: shipcrane gains tune
payload: 'light'
payload_mass_kg: 156
pose: 'A'
q: [0, -1.570796327, 1.1, 1.570796327, 0.5235987756, 0]
kp: [215000.0, 215000.0, 73000.0, 36000.0, 36000.0, 7300.0]
ki: [300000.0, 300000.0, 100000.0, 50000.0, 50000.0, 10000.0]
kd1: [66129.0907831092, 65292.01368458884, 22601.081660049982, 14601.34984666764, 14601.34984666764, 3032.588045077125]
kd2: [79000.0, 78000.0, 27000.0, 13000.0, 13000.0, 2700.0]
integral_limits: [3000.0, 3000.0, 1000.0, 500.0, 500.0, 100.0]
tuning:
  spec: "setpoint-weights.yaml"
  spec_sha256: "27f1c4dd8e9195026a8f58bd50bab8918c2b1c546154f2a74f508a0279e87509"
  parametrisation: "setpoint_weight"
  values: {weight_joints_1_3: 0.8370770985203697, weight_joints_4_6: 1.1231807574359722}
  objective: "probability, margin 0"
  search_draws: "monte_carlo, 4 draws, seed 2801"
  held_out_draws: "monte_carlo, 24 draws, seed 1503"
  p_search: 0.75
  p_search_interval: [0.30064184258240184, 0.9544127391902995]
  p_held_out: 0.625
  p_held_out_interval: [0.42709962442674276, 0.7884063244045122]
  phase_margin_deg: [57.25428592945184, 54.6908046378114, 57.87047337427353, 63.73716668344298, 56.75762952921613, 63.28186066506768]
  gain_margin: [.inf, .inf, .inf, .inf, .inf, .inf]
  floor_phase_margin_deg: [57.25428592945184, 54.6908046378114, 57.87047337427353, 63.73716668344298, 56.75762952921613, 63.28186066506768]
  floor_gain_margin: [.inf, .inf, .inf, .inf, .inf, .inf]
