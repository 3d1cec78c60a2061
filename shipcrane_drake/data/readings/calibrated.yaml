# A calibrated reading: shipcrane calibrate thesis-fit.yaml (seed 14, 44 points, 102 runs).
# Fit set: heavy_peak, heavy_mean, heavy_insertion, light_peak, light_mean. NOT the default reading: select it with `reading: NAME` in a scenario or `--reading FILE`.
provenance:
  spec: thesis-fit.yaml
  spec_sha256: 53c7ea94b96adb003239a5f2eb987d4223ba07f652d06e4349e3c34ab6ce7320
  seed: 14
  design:
    kind: latin_hypercube
    samples: 40
    seed: 14
    levels: 4
  refine: 4
  set: []
  fit_set:
  - heavy_peak
  - heavy_mean
  - heavy_insertion
  - light_peak
  - light_mean
  held_out_set:
  - repeatability_mean
  - repeatability_max
  - repeatability_mean_uncompensated
  - repeatability_max_uncompensated
  - extraction_error
  - resolution_unresponsive
  - heavy_orientation
  - light_joint6_peak
  - heavy_uncompensated_ratio
  objective: 'mean over the fit set of ((ours - thesis) / thesis)^2 (findings: only
    when missed)'
  runs: 102
  runs_this_session: 0
  points_evaluated: 44
  written: '2026-12-18T13:49:46+00:00'
  best_stage: refine-4
  loss:
    default: 0.1420231882366183
    calibrated: 0.041695643141230476
  held_out_reproduced:
    default: 1
    calibrated: 1
    of: 9
plant_assumptions:
  gear_ratio_r: 4.033854228153791
  lever_arm_m: 0.1682165379849594
  table_c2_sigma3_toward_printed: 0.0
  table_c2_sigma4_toward_printed: 0.01492649524196406
  profile: trapezoid
  ramp_fraction: 0.1
  pose_a_q3_m: 1.0952282167006342
