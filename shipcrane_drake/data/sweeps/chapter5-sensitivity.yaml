# The thesis's Sec. 5.2 (future work) list as a Monte Carlo study: "sensitivity to
# factors like sensor error, model parameter uncertainty, uncompensated disturbances
# (wind, etc.), and un-modeled behavior in compensated disturbances (friction and
# ship motions)". Every factor is drawn at once, so each point is one plausible
# day at sea; `shipcrane sweep analyse` ranks the factors (standardized regression
# coefficients) and gives P(target holds) with Wilson 95 % intervals.
#
# Magnitudes: the sensor faults of data/faults.yaml, drawn between none and that
# magnitude (biases: either sign), not switched on or off; the controller model's
# payload mass +-10 % and COM +-5 cm; the plant's friction (Tables C.1/C.2) scaled
# by 0.7-1.3 from the start; wind up to Beaufort 6 (12 m/s, 2 m/s gusts) from any
# direction; the deck motion's amplitudes 0.8-1.2 of Tables 4.6-4.7, at any phase.
# These are faults and disturbances, not thesis values changed: every thesis table
# and trajectory stays as printed (docs/model.md, "Sensor and model faults").
#
# Runs: the whole light-payload task on the moving deck (Table 4.3's target) and the
# whole heavy task on the fixed base (Table 4.1's A-E and insertion targets).
name: chapter5-sensitivity
description: "Sec. 5.2: sensor errors, payload model, friction drift, wind and ship motion, drawn together (Monte Carlo)"
runs:
  - label: light-deck
    scenario: ship-motion
    variant: compensated
    set:
      - "ship_motion=custom"
  - label: heavy-fixed
    scenario: heavy-payload
    variant: compensated
set:
  # Tables 4.6-4.7 as a custom deck motion, so that its amplitudes and phases can be drawn
  # (used by the light-deck run, whose ship_motion is custom; the heavy run's base is fixed)
  - "ship_motion_spec={pitch_amplitude_deg: 2.0, pitch_period_s: 10.5, roll_amplitude_deg: 13.0, roll_period_s: 20.8, surge_amplitude_g: 0.078, surge_period_s: 20.8, sway_amplitude_g: 0.144, sway_period_s: 20.8, heave_amplitude_g: 0.354, heave_period_s: 20.8}"
  - "faults={seed: 21, load_cells: {bias_n: [0.0, 0.0, 0.0]}, base_sensors: {tilt_bias_deg: [0.0, 0.0], acceleration_bias_m_s2: [0.0, 0.0, 0.0]}, payload_model: {com_offset_m: [0.0, 0.0, 0.0]}, friction_drift: {final_scale: 1.0, start_s: 0.0, end_s: 0.0}}"
parameters:
  # sensor errors (data/faults.yaml magnitudes)
  - {name: encoder_noise_deg, path: faults.encoder.noise_deg, low: 0.0, high: 0.010986328125, unit: deg}
  - {name: encoder_noise_m, path: faults.encoder.noise_m, low: 0.0, high: 2.5e-5, unit: m}
  - {name: load_cell_noise_n, path: faults.load_cells.noise_n, low: 0.0, high: 100.0, unit: N}
  - {name: load_cell_bias_1_n, path: "faults.load_cells.bias_n[0]", low: -200.0, high: 200.0, unit: N}
  - {name: load_cell_bias_2_n, path: "faults.load_cells.bias_n[1]", low: -500.0, high: 500.0, unit: N}
  - {name: load_cell_bias_3_n, path: "faults.load_cells.bias_n[2]", low: -100.0, high: 100.0, unit: N}
  - {name: tilt_noise_deg, path: faults.base_sensors.tilt_noise_deg, low: 0.0, high: 0.02, unit: deg}
  - {name: pitch_bias_deg, path: "faults.base_sensors.tilt_bias_deg[0]", low: -0.1, high: 0.1, unit: deg}
  - {name: roll_bias_deg, path: "faults.base_sensors.tilt_bias_deg[1]", low: -0.1, high: 0.1, unit: deg}
  - {name: accel_noise_m_s2, path: faults.base_sensors.acceleration_noise_m_s2, low: 0.0, high: 0.05, unit: m/s^2}
  - {name: accel_bias_x_m_s2, path: "faults.base_sensors.acceleration_bias_m_s2[0]", low: -0.02, high: 0.02, unit: m/s^2}
  - {name: accel_bias_y_m_s2, path: "faults.base_sensors.acceleration_bias_m_s2[1]", low: -0.02, high: 0.02, unit: m/s^2}
  - {name: accel_bias_z_m_s2, path: "faults.base_sensors.acceleration_bias_m_s2[2]", low: -0.05, high: 0.05, unit: m/s^2}
  # model parameter uncertainty: the controller model's payload
  - {name: payload_mass_error, path: faults.payload_model.mass_error, low: -0.1, high: 0.1, unit: "-"}
  - {name: payload_com_x_m, path: "faults.payload_model.com_offset_m[0]", low: -0.05, high: 0.05, unit: m}
  - {name: payload_com_y_m, path: "faults.payload_model.com_offset_m[1]", low: -0.05, high: 0.05, unit: m}
  - {name: payload_com_z_m, path: "faults.payload_model.com_offset_m[2]", low: -0.05, high: 0.05, unit: m}
  # un-modelled behaviour of a compensated disturbance: friction (Tables C.1/C.2 x scale)
  - {name: friction_scale, path: faults.friction_drift.final_scale, low: 0.7, high: 1.3, unit: "-"}
  # an uncompensated disturbance: wind on the payload
  - {name: wind_mean_m_s, path: faults.wind.mean_speed_m_s, low: 0.0, high: 12.0, unit: m/s}
  - {name: wind_gust_m_s, path: faults.wind.gust_std_m_s, low: 0.0, high: 2.0, unit: m/s}
  - {name: wind_direction_deg, path: faults.wind.direction_deg, low: 0.0, high: 360.0, unit: deg}
  # un-modelled behaviour of a compensated disturbance: the ship motion (light-deck run only)
  - {name: pitch_amplitude_deg, path: ship_motion_spec.pitch_amplitude_deg, low: 1.6, high: 2.4, unit: deg}
  - {name: roll_amplitude_deg, path: ship_motion_spec.roll_amplitude_deg, low: 10.4, high: 15.6, unit: deg}
  - {name: heave_amplitude_g, path: ship_motion_spec.heave_amplitude_g, low: 0.2832, high: 0.4248, unit: g}
  - {name: sway_amplitude_g, path: ship_motion_spec.sway_amplitude_g, low: 0.1152, high: 0.1728, unit: g}
  - {name: pitch_phase_deg, path: ship_motion_spec.pitch_phase_deg, low: 0.0, high: 360.0, unit: deg}
  - {name: roll_phase_deg, path: ship_motion_spec.roll_phase_deg, low: 0.0, high: 360.0, unit: deg}
  - {name: heave_phase_deg, path: ship_motion_spec.heave_phase_deg, low: 0.0, high: 360.0, unit: deg}
design: {kind: monte_carlo, samples: 100, seed: 2005}
metrics:
  - "targets_judged[light_all].meets_target"          # Table 4.3, light task on the deck
  - "targets_judged[heavy_a_to_e].meets_target"       # Table 4.1, heavy A-E motions
  - "targets_judged[heavy_insertion].meets_target"    # Table 4.1, heavy insertion E-F
  - "targets_judged[light_all].peak_translational_error_m"
  - "targets_judged[heavy_a_to_e].peak_translational_error_m"
  - "targets_judged[heavy_insertion].peak_translational_error_m"
  - "targets_judged[light_all].peak_orientation_error_deg"
  - "targets_judged[heavy_a_to_e].peak_orientation_error_deg"
  - peak_translational_error_m
  - mean_translational_error_m
  - meets_targets
