# Beyond the thesis (docs/model.md, "Irregular seas"): the light-payload task (Sec. 4.3.2) on a deck in sea state 4
# (WMO code 4: Hs 1.875 m, Tp 8.8 s; data/rao/generic-100m-vessel.csv, an
# analytic approximation of a generic 100 m vessel, waves from 30 deg off
# the bow). An example, not one of the report's studies: it lives outside
# data/scenarios, so `shipcrane report` does not run it. Run it with
#   shipcrane run <package>/data/examples/light-payload-sea-state-4.yaml
name: light-payload-sea-state-4
description: "light-payload task on a sea-state-4 deck (irregular sea), compensated and not"
commands_from: light-payload
study: "Irregular seas"
analysis: tracking
ship_motion: sea_state
sea_state:
  source: wave_spectrum
  seed: 4
  components: 200
  wave:
    sea_state_code: 4
    heading_deg: 150
    rao_file: generic-100m-vessel.csv
diagram:
  payload: light
  gains: auto
  start_pose: A
segment_targets:
  - {target: light_all, segments: [A-B, B-C, C-D, D-E, E-F]}
variants:
  - {name: compensated, description: "sea state 4, compensated (Eq. 3.4)"}
  - {name: uncompensated, description: "sea state 4, gravity feed-forward only (Eq. 3.2)", ship_compensation: false}
