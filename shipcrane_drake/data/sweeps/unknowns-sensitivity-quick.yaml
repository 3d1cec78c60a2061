# Issue 14, the 2-core companion of `unknowns-sensitivity`: every unknown of
# data/unknowns.yaml (their bounds and reasons: docs/model.md "Unknowns and their
# bounds") on the runs behind each row of issue 14's table (the heavy task and
# its orientation, the repeatability test with and without compensation, the
# friction extraction, the square wave without compensation) and the light task,
# in a Latin hypercube of 30 points. `shipcrane sweep analyse` ranks them
# (standardized regression coefficients); the report's "Which assumptions decide
# the numbers" reads the committed result. 30 points over 9 unknowns give rough
# indices and the range each result reaches within the bounds; the full spec
# (200 points, every study and variant) gives the real ones.
#
# Cost (simulated s per point, `shipcrane list`): heavy 41, light 56, resolution
# without compensation 20, repeatability 162 + 99, extraction 56 = 434 s; x 30
# points = 13,020 simulated s (180 runs): ~45-60 minutes on 2 cores.
name: unknowns-sensitivity-quick
description: "issue 14: every unknown on the runs behind each missed thesis result, 30-point Latin hypercube"
runs:
  - {label: heavy, scenario: heavy-payload, variant: compensated}                       # Table 4.2; Sec. 4.3.1 < 1 deg
  - {label: light, scenario: light-payload, variant: compensated}                       # Table 4.4; joint 6 1.04 deg
  - {label: resolution-uncompensated, scenario: resolution, variant: no-friction-compensation}   # "virtually unresponsive"
  - {label: repeatability, scenario: repeatability, variant: compensated}               # Table 4.5
  - {label: repeatability-uncompensated, scenario: repeatability, variant: no-friction-compensation}   # Table 4.5, 13x
  - {label: extraction, scenario: friction-extraction, variant: compensated}            # Table 4.8
unknowns: [all]
design: {kind: latin_hypercube, samples: 30, seed: 1414}
metrics:
  - peak_translational_error_m                          # Tables 4.2, 4.4: peak
  - mean_translational_error_m                          # Tables 4.2, 4.4: mean
  - "targets_judged[heavy_insertion].peak_translational_error_m"   # Table 4.2: E-F
  - peak_orientation_error_deg                          # Sec. 4.3.1: < 1 deg (heavy)
  - "peak_joint_error_deg[5]"                           # Sec. 4.3.2: joint 6, 1.04 deg (light)
  - mean_final_error_m                                  # Table 4.5 (repeatability runs)
  - max_final_error_m
  - mean_percent_error                                  # Table 4.8 (extraction)
  - peak_axis_error_m                                   # Sec. 4.3.3 (resolution)
  - "targets_judged[heavy_a_to_e].meets_target"
  - "targets_judged[light_all].meets_target"
