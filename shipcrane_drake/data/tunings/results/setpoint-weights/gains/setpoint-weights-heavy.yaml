# Joint PID gains of Eq. 2.11 (Kp, KI, KD1, KD2) and Eq. 2.12 limits, joints 1-6;
# units as Tables B.1-B.3 (N m/rad ...; per metre for joint 3).
# Written by `shipcrane gains tune` (shipcrane_drake/tuning/): NOT the thesis's gains and no default;
# a scenario runs them with `gains: file` and `gain_file:`. `tuning:` says what they were tuned on.
name: setpoint-weights-heavy
source: shipcrane gains tune
payload: 'heavy'
payload_mass_kg: 1360.78
pose: 'A'
q: [0, -1.570796327, 1.1, 1.570796327, 0.5235987756, 0]
kp: [210000.0, 205000.0, 66500.0, 33000.0, 34000.0, 6800.0]
ki: [200000.0, 200000.0, 66000.0, 33000.0, 33000.0, 6700.0]
kd1: [92078.48083724067, 87893.09534463882, 28460.62134969257, 19094.072876411527, 19655.663255129515, 3931.1326510259028]
kd2: [110000.0, 105000.0, 34000.0, 17000.0, 17500.0, 3500.0]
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
  phase_margin_deg: [66.50140045180461, 64.59334706988753, 66.05249380921651, 74.1218875786293, 73.86238373365677, 73.86154079060583]
  gain_margin: [.inf, .inf, .inf, .inf, .inf, .inf]
  floor_phase_margin_deg: [66.50140045180461, 64.59334706988753, 66.05249380921651, 74.1218875786293, 73.86238373365677, 73.86154079060583]
  floor_gain_margin: [.inf, .inf, .inf, .inf, .inf, .inf]
