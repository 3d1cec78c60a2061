# The model-based variant's rate gyros (issue 15): how much gyro noise its deck-rotation terms stand,
# and what the optional low-pass (diagram.gyro_filter_s) buys. docs/model.md, "The rate gyros' noise".
#
# The variant differentiates the gyro reading to get the deck's rotational acceleration alpha, so
# white noise of sigma per 1 ms sample reaches alpha as sqrt(2) sigma / T (x1414), against a true
# alpha of ~1.2 deg/s^2 on the thesis's deck motion. Single runs: 0.1 deg/s rms (an industrial MEMS
# gyro's noise at full bandwidth is ~0.1-0.2 deg/s rms) stops the light task at 1.6 s on joint 4's
# torque limit; with a 0.1 s filter the same run ends as the noiseless one does.
#
# Grid: gyro noise 0-0.2 deg/s rms per sample x the filter's time constant (none, 30 ms, 100 ms) x
# two noise seeds; the light task on the thesis's deck motion, model-based variant (the thesis's
# design reads no gyro). The gyro biases stay 0: a [0.05, -0.05, 0.02] deg/s bias moved the single
# run's peak by < 0.01 cm. 6 x 3 x 2 = 36 runs (~15-25 min on 2 cores).
name: gyro-noise
description: "The model-based variant on the deck: gyro noise x the gyro filter's time constant (grid, 2 seeds)"
runs:
  - {label: model-based-deck, scenario: ship-motion, variant: model-based}
parameters:
  - {name: gyro_noise_deg_s, path: faults.base_sensors.gyro_noise_deg_s, distribution: choice,
     values: [0.0, 0.01, 0.02, 0.05, 0.1, 0.2], unit: deg/s}
  - {name: gyro_filter_s, path: diagram.gyro_filter_s, distribution: choice, values: [0.0, 0.03, 0.1], unit: s}
  - {name: seed, path: faults.seed, distribution: choice, values: [16, 17]}
design: {kind: grid}
metrics:
  - "targets_judged[light_all].meets_target"          # Table 4.3
  - "targets_judged[light_all].peak_translational_error_m"
  - "targets_judged[light_all].peak_orientation_error_deg"
  - peak_translational_error_m
  - mean_translational_error_m
  - meets_targets
  - friedland_park_loop_gain.peak
