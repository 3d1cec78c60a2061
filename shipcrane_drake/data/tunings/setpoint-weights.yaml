# Set-point weights that hold every Table 4.1/4.3 target under model error (`shipcrane gains tune`;
# docs/tuning.md). The parametrisation is Eq. 2.11's derivative set-point weight b, KD1 = b KD2, one for
# the screw-driven joints 1-3 and one for the wrist joints 4-6, the same in Tables B.1 (heavy) and B.2
# (light): the thesis's tables have b = 0.36-0.39 (B.1) and 0.56-0.59 (B.2), the `setpoint-weight-1`
# variant b = 1 on every joint. The start point is Table B.1's weights (their mean per group) on both
# payloads. Per joint (six weights) is a spec away; two keep the search affordable on 2 cores.
#
# KD1 multiplies only q_desired, so no loop margin moves (the margin floor holds by construction). Two of
# the hard constraints are set from what the thesis design itself does on these tasks, and say so:
# - loop_gain_below 1.3, not 1: the Friedland-Park feed-through loop gain (Eq. 3.18, J = diag M) of the
#   thesis design peaks at 0.97 on the heavy task and 1.16 on the deck task with the exact model
#   (docs/model.md), and the controller's +-10 % inertia errors scale it by up to 1.1; a bound of 1 would
#   refuse the thesis design itself. 1.3 refuses gains that drive the estimators harder than that.
# - allow_runaway_stops true: the thesis design stops on 25 of model-based-robustness's 200 heavy draws;
#   on the first 107, it stops on 11 and KD1 = KD2 on 14, 11 of them the same draws (the estimators'
#   feed-through divergence, joints 4-6). No PID gain removes it, so a stop counts as a draw that fails
#   (margin -1), and the held-out stops are reported.
#
# The draws are model-based-robustness's errors (payload, links, friction, base sensors, deck-sensor
# lag; the same bounds). The search sees 4 draws of seed 2801; the held-out draws are seed 1503's first
# 24: the draws model-based-robustness and setpoint-weight-robustness ran, so the thesis design, the
# model-based variant and KD1 = KD2 are compared with the tuned weights on the same held-out draws from
# those committed sweeps (validate_baseline is off: the base gains' held-out runs are that sweep's
# `thesis` rows).
#
# Cost: (1 + 6 + 3) candidates x 4 draws x 2 tasks = 80 search runs, then 24 x 2 held-out runs:
# 128 runs, ~1 h on 2 quiet cores at ~130 runs/h (2.3 h measured on a slow 2-core machine shared with
# other work, ~60 runs/h). More held-out draws: raise held_out.samples and --resume (the search's stages
# are unchanged by it, and its proposal too: the held-out draws never reach the search).
name: setpoint-weights
description: "Eq. 2.11's set-point weight (joints 1-3, joints 4-6), searched for P(every Table 4.1/4.3 target holds) under model-based-robustness's model errors"
runs:
  - {label: heavy, scenario: heavy-payload, variant: compensated}
  - {label: deck, scenario: ship-motion, variant: compensated}
gains:
  kind: setpoint_weight
  parameters:
    - {name: weight_joints_1_3, joints: [1, 2, 3], low: 0.0, high: 1.3}   # the screw-driven joints (torque loops)
    - {name: weight_joints_4_6, joints: [4, 5, 6], low: 0.0, high: 1.3}   # the wrist (Friedland-Park estimators)
objective: {kind: probability, margin: 0.0}
constraints:
  margin_floor: {phase_deg: null, gain_margin: null}   # the thesis design's own, per joint
  actuator_peak_max: 1.0
  loop_gain_below: 1.3          # see above
  allow_runaway_stops: true     # see above
draws:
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
  search: {kind: monte_carlo, samples: 4, seed: 2801}
  held_out: {kind: monte_carlo, samples: 24, seed: 1503}
search: {samples: 6, refine: 3, seed: 2802}
validate_baseline: false
