# The Friedland-Park estimators' J under model error (docs/model.md, "The Friedland-Park estimators'
# velocity feed-through"): the heavy task of model-based-robustness, both architectures, with J read
# as the apparent inertia 1/diag(M^-1) (diagram.friedland_park_inertia: apparent) instead of diag M.
# With diag M the thesis design diverged on 5 of the first 82 draws (the model-based variant on 4):
# the estimate's velocity feed-through loop (Eq. 3.18) passed its limit.
#
# The draws are model-based-robustness's: the same set, parameters, design and seed, so sample k
# here is sample k there (tests/test_estimator_loop.py checks it). Its `thesis` and `model-based`
# rows are this sweep's baseline, read by sample index; the deck task is left out (the thesis design
# met Table 4.3 on 80 of 81 draws there). 2 x 200 = 400 runs (~5 h on 2 slow cores).
name: estimator-inertia-robustness
description: "The heavy task of model-based-robustness with the Friedland-Park J read as the apparent inertia (the same draws)"
runs:
  - {label: thesis-apparent, scenario: heavy-payload, variant: compensated, set: ["diagram.friedland_park_inertia=apparent"]}
  - {label: model-based-apparent, scenario: heavy-payload, variant: model-based, set: ["diagram.friedland_park_inertia=apparent"]}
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
  - "targets_judged[heavy_a_to_e].peak_translational_error_m"
  - "targets_judged[heavy_insertion].peak_translational_error_m"
  - "targets_judged[heavy_a_to_e].peak_orientation_error_deg"
  - "targets_judged[heavy_insertion].peak_orientation_error_deg"
  - peak_translational_error_m
  - mean_translational_error_m
  - meets_targets
  - friedland_park_loop_gain.peak                     # the estimators' feed-through loop gain, peak over the run
