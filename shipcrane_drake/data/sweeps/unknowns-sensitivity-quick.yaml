# Issue 14, the 2-core companion of `unknowns-sensitivity`: the unknowns that
# move the light and heavy tasks (data/unknowns.yaml, their bounds and reasons;
# docs/model.md "Unknowns and their bounds"), on those two tasks only, in a Latin
# hypercube of 30 points: `shipcrane sweep analyse` ranks them (standardized
# regression coefficients; 30 points give rough indices, the full spec the real ones).
#
# Cost: (41 + 56) simulated s x 30 points = 2910 simulated s; at ~2.7x faster than
# real time, about 18 core-minutes: ~10-15 minutes on 2 cores.
name: unknowns-sensitivity-quick
description: "issue 14: the unknowns' effect on the heavy and light tasks (Tables 4.2, 4.4), 30-point Latin hypercube"
runs:
  - {label: heavy, scenario: heavy-payload, variant: compensated}
  - {label: light, scenario: light-payload, variant: compensated}
unknowns: [all]
design: {kind: latin_hypercube, samples: 30, seed: 1414}
metrics:
  - peak_translational_error_m                          # Tables 4.2, 4.4: peak
  - mean_translational_error_m                          # Tables 4.2, 4.4: mean
  - "targets_judged[heavy_insertion].peak_translational_error_m"   # Table 4.2: E-F
  - peak_orientation_error_deg                          # Sec. 4.3.1: < 1 deg (heavy)
  - "peak_joint_error_deg[5]"                           # Sec. 4.3.2: joint 6, 1.04 deg (light)
  - "targets_judged[heavy_a_to_e].meets_target"
  - "targets_judged[light_all].meets_target"
