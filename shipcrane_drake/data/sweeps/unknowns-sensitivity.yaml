# Issue 14: which assumptions decide the thesis's numbers. Every unknown of
# data/unknowns.yaml (its bounds and reasons: docs/model.md "Unknowns and their
# bounds"; nothing the thesis fixes is among them) within its bounds, on every
# Chapter 4 study and comparison variant of issue 14's table; each unknown is set
# only on the runs of the studies it can move (the square wave's edge time on the
# resolution runs, the repeatability draw on the repeatability runs). A Latin
# hypercube of 200 points: `shipcrane sweep analyse` gives each result's
# standardized regression coefficients on the unknowns, and the table shows
# whether any point reproduces the thesis's number or finding.
#
# Cost (simulated s per point, `shipcrane list`): heavy x 2 variants 82, light x 2
# 112, resolution x 2 40, repeatability 162 + 99, friction extraction 56, ship
# motion x 2 112 = 663 s; x 200 points = 132,600 simulated s = 2,200 runs. At ~2.7x
# faster than real time: ~13.6 core-hours (~7 h on 2 cores): a cluster job
# (`--scheduler tcp://HOST:8786`). The 2-core companion: unknowns-sensitivity-quick.
name: unknowns-sensitivity
description: "issue 14: every unknown within its bounds, on every Chapter 4 study (200-point Latin hypercube)"
runs:
  - {label: heavy, scenario: heavy-payload, variant: compensated}                       # Table 4.2; Sec. 4.3.1 < 1 deg
  - {label: heavy-uncompensated, scenario: heavy-payload, variant: no-friction-compensation}   # Fig. 4.5
  - {label: light, scenario: light-payload, variant: compensated}                       # Table 4.4; joint 6 1.04 deg
  - {label: light-uncompensated, scenario: light-payload, variant: no-friction-compensation}
  - {label: resolution, scenario: resolution, variant: compensated}                     # Sec. 4.3.3 < 3 mm
  - {label: resolution-uncompensated, scenario: resolution, variant: no-friction-compensation}   # "virtually unresponsive"
  - {label: repeatability, scenario: repeatability, variant: compensated}               # Table 4.5
  - {label: repeatability-uncompensated, scenario: repeatability, variant: no-friction-compensation}
  - {label: extraction, scenario: friction-extraction, variant: compensated}            # Table 4.8
  - {label: ship, scenario: ship-motion, variant: compensated}                          # Sec. 4.3.5
  - {label: ship-uncompensated, scenario: ship-motion, variant: uncompensated}
unknowns: [all]
design: {kind: latin_hypercube, samples: 200, seed: 1414}
metrics:
  - peak_translational_error_m
  - mean_translational_error_m
  - "targets_judged[heavy_insertion].peak_translational_error_m"
  - peak_orientation_error_deg
  - "peak_joint_error_deg[5]"
  - mean_final_error_m                  # Table 4.5 (repeatability runs)
  - max_final_error_m
  - mean_percent_error                  # Table 4.8 (extraction)
  - peak_axis_error_m                   # Sec. 4.3.3 (resolution runs)
  - "segments[A-B].peak_translational_error_m"   # Fig. 4.5's parts (heavy and light)
  - "segments[B-C].peak_translational_error_m"
  - "segments[C-D].peak_translational_error_m"
  - "segments[E-F].peak_translational_error_m"
  - "targets_judged[heavy_a_to_e].meets_target"
  - "targets_judged[light_all].meets_target"
  - "targets_judged[resolution].meets_target"
