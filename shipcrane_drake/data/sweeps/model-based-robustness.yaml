# Issue 15, item 3: is the model-based feed-forward's complexity worth it when its model is wrong?
# Sec. 1.3: "model-based controllers can potentially provide performance far superior to what is
# achievable with decentralized linear control, but they also require considerably more complexity".
# Both architectures run on the same draws: the thesis's design (PID + Eq. 3.4, compensated) and the
# model-based variant (+ M q-ddot_d + C q-dot_d, deck rotation, (KD2 - KD1) velocity; docs/model.md,
# "The model-based variant"). `shipcrane sweep analyse` gives P(target holds) per run label with
# Wilson 95 % intervals and the peak-error distributions.
#
# The errors (faults, docs/model.md "Sensor and model faults"; not thesis values changed):
# - the controller's payload (gravity model and feed-forward alike): mass +-10 %, COM +-5 cm per axis;
# - the controller's links 1-6 (both models): mass and rotational inertia +-10 % each;
# - the plant's friction (Tables C.1/C.2) x 0.7-1.3 from the first step (start_s = end_s = 0);
# - the base-sensor errors of data/faults.yaml, drawn between none and that magnitude (biases: either
#   sign); the rate gyros have no data/faults.yaml magnitude and stay exact;
# - a 20-50 ms lag of the deck sensors (inclinometers, accelerometer, and the model-based variant's
#   rate gyros), rounded to the 1 ms controller period.
# The base sensors and the lag matter only on a moving deck (on the fixed base Eq. 3.4 reads a level,
# still base plus the sensor errors), hence the two runs of the light task on the deck.
#
# Runs per draw: the whole heavy task on the fixed base (Table 4.1: A-E and insertion) and the whole
# light task on the thesis's deck motion (Table 4.3), each with both architectures: 4 x 200 = 800
# (~2.6 h on 2 cores at ~310 runs/h). The first 40 draws ran first (160 runs); a Monte Carlo design
# only appends draws when it grows, so `shipcrane sweep model-based-robustness --out DIR --resume` on
# that folder runs only the new ones.
name: model-based-robustness
description: "Issue 15 item 3: thesis vs model-based under payload, link, friction and base-sensor errors and a deck-sensor lag (Monte Carlo)"
runs:
  - {label: thesis, scenario: heavy-payload, variant: compensated}
  - {label: model-based, scenario: heavy-payload, variant: model-based}
  - {label: thesis-deck, scenario: ship-motion, variant: compensated}
  - {label: model-based-deck, scenario: ship-motion, variant: model-based}
set:
  # the lists the index paths below set, and a constant friction scale
  - "faults={seed: 15, base_sensors: {tilt_bias_deg: [0.0, 0.0], acceleration_bias_m_s2: [0.0, 0.0, 0.0]}, payload_model: {com_offset_m: [0.0, 0.0, 0.0]}, link_model: {inertia_error: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]}, friction_drift: {final_scale: 1.0, start_s: 0.0, end_s: 0.0}}"
parameters:
  # the controller's payload (Sec. 2.4.2: the operator identifies it)
  - {name: payload_mass_error, path: faults.payload_model.mass_error, low: -0.1, high: 0.1, unit: "-"}
  - {name: payload_com_x_m, path: "faults.payload_model.com_offset_m[0]", low: -0.05, high: 0.05, unit: m}
  - {name: payload_com_y_m, path: "faults.payload_model.com_offset_m[1]", low: -0.05, high: 0.05, unit: m}
  - {name: payload_com_z_m, path: "faults.payload_model.com_offset_m[2]", low: -0.05, high: 0.05, unit: m}
  # the controller's links (Table A.2)
  - {name: link_1_inertia_error, path: "faults.link_model.inertia_error[0]", low: -0.1, high: 0.1, unit: "-"}
  - {name: link_2_inertia_error, path: "faults.link_model.inertia_error[1]", low: -0.1, high: 0.1, unit: "-"}
  - {name: link_3_inertia_error, path: "faults.link_model.inertia_error[2]", low: -0.1, high: 0.1, unit: "-"}
  - {name: link_4_inertia_error, path: "faults.link_model.inertia_error[3]", low: -0.1, high: 0.1, unit: "-"}
  - {name: link_5_inertia_error, path: "faults.link_model.inertia_error[4]", low: -0.1, high: 0.1, unit: "-"}
  - {name: link_6_inertia_error, path: "faults.link_model.inertia_error[5]", low: -0.1, high: 0.1, unit: "-"}
  # the plant's friction, the controllers not told (Sec. 1.2.1)
  - {name: friction_scale, path: faults.friction_drift.final_scale, low: 0.7, high: 1.3, unit: "-"}
  # the base sensors (data/faults.yaml magnitudes) and their lag
  - {name: tilt_noise_deg, path: faults.base_sensors.tilt_noise_deg, low: 0.0, high: 0.02, unit: deg}
  - {name: pitch_bias_deg, path: "faults.base_sensors.tilt_bias_deg[0]", low: -0.1, high: 0.1, unit: deg}
  - {name: roll_bias_deg, path: "faults.base_sensors.tilt_bias_deg[1]", low: -0.1, high: 0.1, unit: deg}
  - {name: accel_noise_m_s2, path: faults.base_sensors.acceleration_noise_m_s2, low: 0.0, high: 0.05, unit: m/s^2}
  - {name: accel_bias_x_m_s2, path: "faults.base_sensors.acceleration_bias_m_s2[0]", low: -0.02, high: 0.02, unit: m/s^2}
  - {name: accel_bias_y_m_s2, path: "faults.base_sensors.acceleration_bias_m_s2[1]", low: -0.02, high: 0.02, unit: m/s^2}
  - {name: accel_bias_z_m_s2, path: "faults.base_sensors.acceleration_bias_m_s2[2]", low: -0.05, high: 0.05, unit: m/s^2}
  - {name: sensor_lag_s, path: faults.base_sensors.lag_s, low: 0.02, high: 0.05, unit: s}
design: {kind: monte_carlo, samples: 200, seed: 1503}
metrics:
  - "targets_judged[heavy_a_to_e].meets_target"       # Table 4.1, heavy A-E motions
  - "targets_judged[heavy_insertion].meets_target"    # Table 4.1, heavy insertion E-F
  - "targets_judged[light_all].meets_target"          # Table 4.3, light task on the deck
  - "targets_judged[heavy_a_to_e].peak_translational_error_m"
  - "targets_judged[heavy_insertion].peak_translational_error_m"
  - "targets_judged[light_all].peak_translational_error_m"
  - "targets_judged[heavy_a_to_e].peak_orientation_error_deg"
  - "targets_judged[heavy_insertion].peak_orientation_error_deg"
  - "targets_judged[light_all].peak_orientation_error_deg"
  - peak_translational_error_m
  - mean_translational_error_m
  - meets_targets
