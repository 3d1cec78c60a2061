# Issue 14: which Table C.2 readings let the arm do the thesis's heavy task. The breakaway check
# (`shipcrane feasibility`: the payload held still at pose A) bounds sigma3/sigma4 loosely; in
# motion the compensated joint 4 needs more than its motor limit (data/arms/garretson-2005.yaml (actuators):
# 26 kN m, twice the heaviest holding torque) for much of that box, and the run stops. The thesis's
# arm did the task, so a plausible reading must let it: this grid finds where, at the operator's
# sharpest plausible ramp (0.1) and the default (0.25), the other unknowns at their defaults.
# Cost: 4 x 5 x 2 = 40 heavy runs (41 simulated s, or less where stopped): ~10 min on 2 cores.
name: table-c2-task-feasibility
description: "issue 14: the Table C.2 readings under which the heavy task runs within the actuator limits"
runs:
  - {label: heavy, scenario: heavy-payload, variant: compensated}
parameters:
  - {name: table_c2_sigma3_toward_printed, path: plant_assumptions.table_c2_sigma3_toward_printed, distribution: choice, values: [0.0, 0.1, 0.2, 0.3]}
  - {name: table_c2_sigma4_toward_printed, path: plant_assumptions.table_c2_sigma4_toward_printed, distribution: choice, values: [0.0, 0.04, 0.08, 0.12, 0.16]}
  - {name: ramp_fraction, path: plant_assumptions.ramp_fraction, distribution: choice, values: [0.1, 0.25]}
design: {kind: grid}
metrics:
  - peak_translational_error_m
  - "targets_judged[heavy_a_to_e].peak_translational_error_m"
  - meets_targets
#
# Result (committed in data/sweeps/results/table-c2-task-feasibility/, 2026-12-18): the heavy task
# finishes in every run with s3 <= 0.2 and s4 <= 0.08 (and with s3 = 0 up to s4 = 0.16, s3 = 0.1 up
# to 0.12); it stops (joint 4 command > 26 kN m, at t = 1.2-1.4 s, before the first motion) at
# s3 = 0.3 from s4 = 0.08, at s3 = 0.2 from s4 = 0.12, at s3 = 0.1 from s4 = 0.16 (ramp 0.25).
# data/unknowns.yaml bounds Table C.2's scales to [0, 0.2] x [0, 0.08].
