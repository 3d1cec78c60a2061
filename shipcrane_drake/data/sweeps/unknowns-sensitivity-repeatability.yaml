# Issue 14, the rest of `unknowns-sensitivity-quick`: the unknowns that move the
# repeatability test (Sec. 4.3.4, Table 4.5: 25 random moves with the heavy payload,
# with and without friction compensation), in a Latin hypercube of 12 points. It is
# apart because its runs are the long ones (162 + 99 simulated s): 12 points give
# the range Table 4.5's numbers reach within the bounds and rough effects (a linear
# fit on 7 unknowns, the draw of the moves by the spread of its residuals); the full
# spec `unknowns-sensitivity` has 200.
#
# Cost: 261 simulated s x 12 points = 3,132 simulated s (24 runs): 25-45 minutes on
# 2 cores.
name: unknowns-sensitivity-repeatability
description: "issue 14: the unknowns on the repeatability test (Table 4.5), 12-point Latin hypercube"
runs:
  - {label: repeatability, scenario: repeatability, variant: compensated}               # Table 4.5
  - {label: repeatability-uncompensated, scenario: repeatability, variant: no-friction-compensation}   # Table 4.5, 13x
unknowns: [all]
design: {kind: latin_hypercube, samples: 12, seed: 1415}
metrics:
  - peak_translational_error_m
  - mean_final_error_m                                  # Table 4.5: mean
  - max_final_error_m                                   # Table 4.5: max
