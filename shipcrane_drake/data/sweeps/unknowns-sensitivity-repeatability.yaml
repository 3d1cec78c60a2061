# Issue 14, the rest of `unknowns-sensitivity-quick`: the unknowns that move the
# repeatability test (Sec. 4.3.4, Table 4.5: 25 random moves with the heavy payload,
# with and without friction compensation). It is apart because its runs are the
# long ones (162 + 99 simulated s), and a Monte Carlo design because that one can
# grow: raise `samples` and `--resume` the committed folder (docs/sweeps.md), and
# only the new draws run. 8 draws give the range Table 4.5's numbers reach within
# the bounds and how many reproduce the thesis; the effects of 7 unknowns need at
# least 9 (a linear fit; the draw of the moves by the spread of its residuals), and
# 24 or more to mean much. The full spec `unknowns-sensitivity` has 200.
#
# Cost: 261 simulated s per draw; 8 draws = 2,088 simulated s (16 runs): 15-30
# minutes on 2 cores.
name: unknowns-sensitivity-repeatability
description: "issue 14: the unknowns on the repeatability test (Table 4.5), Monte Carlo (growable)"
runs:
  - {label: repeatability, scenario: repeatability, variant: compensated}               # Table 4.5
  - {label: repeatability-uncompensated, scenario: repeatability, variant: no-friction-compensation}   # Table 4.5, 13x
unknowns: [all]
design: {kind: monte_carlo, samples: 8, seed: 1415}
metrics:
  - peak_translational_error_m
  - mean_final_error_m                                  # Table 4.5: mean
  - max_final_error_m                                   # Table 4.5: max
