# The repeatability test (Sec. 4.3.4, Table 4.5: 25 random out-and-back moves with the heavy
# payload, 2 s of settling; target: mean final error < 3 mm) over draws of its moves.
#
# The thesis gives the moves' statistics (8.6 cm mean departure, 5 cm/s peak speed), not the
# moves, so `repeatability.seed` (default 4304, the scenario's) picks one arbitrary draw of
# directions and distances (scenarios/generators.py). One draw's mean final error is therefore
# one sample of a distribution; this sweep gives that distribution, with the default reading
# of every other unknown (docs/model.md, "Unknowns and their bounds"), with and without
# friction compensation (the second variant runs the first 15 moves, as Table 4.5's does).
#
# Grid: 15 seeds, the default 4304 among them. 30 seeds would take about 2.3 h on one worker
# of a loaded 2-core machine (one compensated run 173 s and one uncompensated ~105 s of wall
# time there), so 15 seeds (~70 min) it is; the spec grows by adding seeds to `values`
# (a grid restratifies nothing, but a changed spec is a new sweep: run it into a new folder).
name: repeatability-draws
description: "Table 4.5 over 15 draws of the 25 random moves (repeatability.seed), with and without friction compensation"
runs:
  - {label: compensated, scenario: repeatability, variant: compensated}                       # Table 4.5
  - {label: no-compensation, scenario: repeatability, variant: no-friction-compensation}      # Table 4.5, 15 moves
parameters:
  - {name: repeatability_seed, path: repeatability.seed, distribution: choice,
     values: [4304, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14]}
design: {kind: grid}
metrics:
  - mean_final_error_m                  # Table 4.5: mean (target < 3 mm)
  - max_final_error_m                   # Table 4.5: max; with the mean, the mean of the other moves
  - meets_repeatability_target          # mean final error <= 3 mm
  - peak_translational_error_m
