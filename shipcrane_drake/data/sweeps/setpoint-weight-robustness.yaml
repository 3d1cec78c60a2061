# The thesis's gains with KD1 = KD2 (the `setpoint-weight-1` variant; docs/model.md, "Set-point weight 1")
# under model error: does the gain change that meets every Table 4.1 target on the exact model still
# hold when the controller's model, the friction and the deck sensors are wrong?
#
# The draws are model-based-robustness's: the same parameters, design and seed, so sample k here is
# sample k there (tests/test_setpoint_weight.py checks it), and its `thesis`, `model-based`,
# `thesis-deck` and `model-based-deck` rows are this sweep's baseline:
#   shipcrane sweep analyse DIR --baseline <model-based-robustness folder> \
#       --pair thesis:setpoint-weight-1 --pair model-based:setpoint-weight-1
# Runs per draw: the heavy task on the fixed base and the light task on the thesis's deck motion,
# each with KD1 = KD2: 2 x 200 = 400 (~2.5 h on 2 quiet cores). The points are planned draw by draw,
# both tasks of a draw together, so an interrupted sweep holds whole draws; `--resume` runs the rest.
name: setpoint-weight-robustness
description: "The thesis's gains with KD1 = KD2 on model-based-robustness's 200 draws of payload, link, friction and base-sensor errors and a deck-sensor lag (Monte Carlo)"
runs:
  - {label: setpoint-weight-1, scenario: heavy-payload, variant: setpoint-weight-1}
  - {label: setpoint-weight-1-deck, scenario: ship-motion, variant: setpoint-weight-1}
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
