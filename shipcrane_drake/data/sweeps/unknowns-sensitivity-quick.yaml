# Issue 14, the 2-core companion of `unknowns-sensitivity` (with
# `unknowns-sensitivity-repeatability`): every unknown of data/unknowns.yaml that
# moves them (their bounds and reasons: docs/model.md "Unknowns and their bounds")
# on the runs behind the rows of issue 14's table other than the repeatability
# test: the heavy task and its orientation, the light task, the friction
# extraction and the square wave without compensation, in a Latin hypercube of
# 24 points. `shipcrane sweep analyse` ranks them (standardized regression
# coefficients); the report's "Which assumptions decide the numbers" reads the
# committed result. 24 points give rough effects and the range each result
# reaches within the bounds; the full spec (200 points, every study and variant)
# gives the real ones.
#
# Cost (simulated s per point, `shipcrane list`): heavy 41, light 56, resolution
# without compensation 20, extraction 56 = 173 s; x 24 points = 4,152 simulated s
# (96 runs): 35-60 minutes on 2 cores (a run goes at 1-2x real time per worker).
name: unknowns-sensitivity-quick
description: "issue 14: the unknowns on the heavy, light, extraction and square-wave runs, 24-point Latin hypercube"
runs:
  - {label: heavy, scenario: heavy-payload, variant: compensated}                       # Table 4.2; Sec. 4.3.1 < 1 deg
  - {label: light, scenario: light-payload, variant: compensated}                       # Table 4.4; joint 6 1.04 deg
  - {label: resolution-uncompensated, scenario: resolution, variant: no-friction-compensation}   # "virtually unresponsive"
  - {label: extraction, scenario: friction-extraction, variant: compensated}            # Table 4.8
unknowns: [all]
design: {kind: latin_hypercube, samples: 24, seed: 1414}
metrics:
  - peak_translational_error_m                          # Tables 4.2, 4.4: peak
  - mean_translational_error_m                          # Tables 4.2, 4.4: mean
  - "targets_judged[heavy_insertion].peak_translational_error_m"   # Table 4.2: E-F
  - peak_orientation_error_deg                          # Sec. 4.3.1: < 1 deg (heavy)
  - "peak_joint_error_deg[5]"                           # Sec. 4.3.2: joint 6, 1.04 deg (light)
  - mean_percent_error                                  # Table 4.8 (extraction)
  - peak_axis_error_m                                   # Sec. 4.3.3 (resolution)
  - "targets_judged[heavy_a_to_e].meets_target"
  - "targets_judged[light_all].meets_target"
