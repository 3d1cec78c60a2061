# Issue 16, the worst heading: `sea-states` in beam seas. The same light-payload task
# (Table 4.3; compensated by Eq. 3.4 and not) and heavy task (Table 4.1's A-E and insertion
# E-F; compensated) on the generic 100 m vessel (data/rao/generic-100m-vessel.csv), with
# the waves from the side (heading_deg: 90) instead of 30 deg off the bow: the vessel then
# rolls most (its roll natural period, 11 s, lies near the peak periods of WMO states 5-7),
# roll significant amplitude 3.5 deg at state 4, 7.9 at 5, 13.1 at 6 (Table 4.6's
# sinusoid: 13 deg), 13.9 at 7, 18.6 at 8. States 4 to 8, 5 seeds of the random phases
# each; `shipcrane sweep analyse` gives P(target holds) per run label; docs/model.md
# ("Irregular seas") reads the operating limit off this sweep and `sea-states`.
# 75 runs: ~21 min on 2 workers of a fast 2-core machine.
name: sea-states-beam
description: "light task (compensated, uncompensated) and heavy task in beam seas, sea states 4-8, 5 seeds each"
runs:
  - label: beam-sea-state-4-light-compensated
    scenario: ../examples/light-payload-sea-state-4.yaml
    variant: compensated
    set: ["sea_state.wave.sea_state_code=4", "sea_state.wave.heading_deg=90"]
  - label: beam-sea-state-4-light-uncompensated
    scenario: ../examples/light-payload-sea-state-4.yaml
    variant: uncompensated
    set: ["sea_state.wave.sea_state_code=4", "sea_state.wave.heading_deg=90"]
  - label: beam-sea-state-4-heavy-compensated
    scenario: heavy-payload
    variant: compensated
    set: ["ship_motion=sea_state", "sea_state={source: wave_spectrum, components: 200, wave: {sea_state_code: 4, heading_deg: 90, rao_file: generic-100m-vessel.csv}}"]
  - label: beam-sea-state-5-light-compensated
    scenario: ../examples/light-payload-sea-state-4.yaml
    variant: compensated
    set: ["sea_state.wave.sea_state_code=5", "sea_state.wave.heading_deg=90"]
  - label: beam-sea-state-5-light-uncompensated
    scenario: ../examples/light-payload-sea-state-4.yaml
    variant: uncompensated
    set: ["sea_state.wave.sea_state_code=5", "sea_state.wave.heading_deg=90"]
  - label: beam-sea-state-5-heavy-compensated
    scenario: heavy-payload
    variant: compensated
    set: ["ship_motion=sea_state", "sea_state={source: wave_spectrum, components: 200, wave: {sea_state_code: 5, heading_deg: 90, rao_file: generic-100m-vessel.csv}}"]
  - label: beam-sea-state-6-light-compensated
    scenario: ../examples/light-payload-sea-state-4.yaml
    variant: compensated
    set: ["sea_state.wave.sea_state_code=6", "sea_state.wave.heading_deg=90"]
  - label: beam-sea-state-6-light-uncompensated
    scenario: ../examples/light-payload-sea-state-4.yaml
    variant: uncompensated
    set: ["sea_state.wave.sea_state_code=6", "sea_state.wave.heading_deg=90"]
  - label: beam-sea-state-6-heavy-compensated
    scenario: heavy-payload
    variant: compensated
    set: ["ship_motion=sea_state", "sea_state={source: wave_spectrum, components: 200, wave: {sea_state_code: 6, heading_deg: 90, rao_file: generic-100m-vessel.csv}}"]
  - label: beam-sea-state-7-light-compensated
    scenario: ../examples/light-payload-sea-state-4.yaml
    variant: compensated
    set: ["sea_state.wave.sea_state_code=7", "sea_state.wave.heading_deg=90"]
  - label: beam-sea-state-7-light-uncompensated
    scenario: ../examples/light-payload-sea-state-4.yaml
    variant: uncompensated
    set: ["sea_state.wave.sea_state_code=7", "sea_state.wave.heading_deg=90"]
  - label: beam-sea-state-7-heavy-compensated
    scenario: heavy-payload
    variant: compensated
    set: ["ship_motion=sea_state", "sea_state={source: wave_spectrum, components: 200, wave: {sea_state_code: 7, heading_deg: 90, rao_file: generic-100m-vessel.csv}}"]
  - label: beam-sea-state-8-light-compensated
    scenario: ../examples/light-payload-sea-state-4.yaml
    variant: compensated
    set: ["sea_state.wave.sea_state_code=8", "sea_state.wave.heading_deg=90"]
  - label: beam-sea-state-8-light-uncompensated
    scenario: ../examples/light-payload-sea-state-4.yaml
    variant: uncompensated
    set: ["sea_state.wave.sea_state_code=8", "sea_state.wave.heading_deg=90"]
  - label: beam-sea-state-8-heavy-compensated
    scenario: heavy-payload
    variant: compensated
    set: ["ship_motion=sea_state", "sea_state={source: wave_spectrum, components: 200, wave: {sea_state_code: 8, heading_deg: 90, rao_file: generic-100m-vessel.csv}}"]
parameters:
  - {name: seed, path: sea_state.seed, distribution: choice, values: [1, 2, 3, 4, 5]}
design: {kind: grid}
metrics:
  - "targets_judged[light_all].meets_target"
  - "targets_judged[heavy_a_to_e].meets_target"
  - "targets_judged[heavy_insertion].meets_target"
  - "targets_judged[light_all].peak_translational_error_m"
  - "targets_judged[heavy_a_to_e].peak_translational_error_m"
  - "targets_judged[heavy_insertion].peak_translational_error_m"
  - "targets_judged[light_all].peak_orientation_error_deg"
  - peak_translational_error_m
  - mean_translational_error_m
