# Issue 16: the thesis's design in irregular seas. The light-payload task (Table 4.3's
# target; compensated by Eq. 3.4 and not) and the heavy task (Table 4.1's A-E and
# insertion E-F targets; compensated) on a deck moving as a 100 m vessel does in WMO sea
# states 3 to 8 (significant wave height and peak period of the WMO table,
# model/sea_spectra.py; the generic vessel's RAOs, data/rao/generic-100m-vessel.csv;
# waves 30 deg off the bow), each at 5 seeds of the random phases: one seed is one
# 56 s (light) or 41 s (heavy) stretch of that sea. `shipcrane sweep analyse` gives,
# per run label (a sea state and a variant), P(target holds) with its Wilson interval
# and the peak-error distribution; docs/model.md ("Irregular seas") reads the
# operating limit off them. The issue asked for states 3-5; with this vessel they move the
# deck far less than Tables 4.6-4.7 do (roll 2.3 deg significant at state 5 against the
# thesis's 13 deg sinusoid), so no miss appears there and states 6-8 are added to find
# where the design stops meeting its targets. 90 runs: ~24 min on 2 workers of a fast
# 2-core machine (694 s for states 3-5 on 2026-12-16).
name: sea-states
description: "light task (compensated, uncompensated) and heavy task in sea states 3-8, 5 seeds each"
runs:
  - label: sea-state-3-light-compensated
    scenario: ../examples/light-payload-sea-state-4.yaml
    variant: compensated
    set: ["sea_state.wave.sea_state_code=3"]
  - label: sea-state-3-light-uncompensated
    scenario: ../examples/light-payload-sea-state-4.yaml
    variant: uncompensated
    set: ["sea_state.wave.sea_state_code=3"]
  - label: sea-state-3-heavy-compensated
    scenario: heavy-payload
    variant: compensated
    set: ["ship_motion=sea_state", "sea_state={source: wave_spectrum, components: 200, wave: {sea_state_code: 3, heading_deg: 150, rao_file: generic-100m-vessel.csv}}"]
  - label: sea-state-4-light-compensated
    scenario: ../examples/light-payload-sea-state-4.yaml
    variant: compensated
    set: ["sea_state.wave.sea_state_code=4"]
  - label: sea-state-4-light-uncompensated
    scenario: ../examples/light-payload-sea-state-4.yaml
    variant: uncompensated
    set: ["sea_state.wave.sea_state_code=4"]
  - label: sea-state-4-heavy-compensated
    scenario: heavy-payload
    variant: compensated
    set: ["ship_motion=sea_state", "sea_state={source: wave_spectrum, components: 200, wave: {sea_state_code: 4, heading_deg: 150, rao_file: generic-100m-vessel.csv}}"]
  - label: sea-state-5-light-compensated
    scenario: ../examples/light-payload-sea-state-4.yaml
    variant: compensated
    set: ["sea_state.wave.sea_state_code=5"]
  - label: sea-state-5-light-uncompensated
    scenario: ../examples/light-payload-sea-state-4.yaml
    variant: uncompensated
    set: ["sea_state.wave.sea_state_code=5"]
  - label: sea-state-5-heavy-compensated
    scenario: heavy-payload
    variant: compensated
    set: ["ship_motion=sea_state", "sea_state={source: wave_spectrum, components: 200, wave: {sea_state_code: 5, heading_deg: 150, rao_file: generic-100m-vessel.csv}}"]
  - label: sea-state-6-light-compensated
    scenario: ../examples/light-payload-sea-state-4.yaml
    variant: compensated
    set: ["sea_state.wave.sea_state_code=6"]
  - label: sea-state-6-light-uncompensated
    scenario: ../examples/light-payload-sea-state-4.yaml
    variant: uncompensated
    set: ["sea_state.wave.sea_state_code=6"]
  - label: sea-state-6-heavy-compensated
    scenario: heavy-payload
    variant: compensated
    set: ["ship_motion=sea_state", "sea_state={source: wave_spectrum, components: 200, wave: {sea_state_code: 6, heading_deg: 150, rao_file: generic-100m-vessel.csv}}"]
  - label: sea-state-7-light-compensated
    scenario: ../examples/light-payload-sea-state-4.yaml
    variant: compensated
    set: ["sea_state.wave.sea_state_code=7"]
  - label: sea-state-7-light-uncompensated
    scenario: ../examples/light-payload-sea-state-4.yaml
    variant: uncompensated
    set: ["sea_state.wave.sea_state_code=7"]
  - label: sea-state-7-heavy-compensated
    scenario: heavy-payload
    variant: compensated
    set: ["ship_motion=sea_state", "sea_state={source: wave_spectrum, components: 200, wave: {sea_state_code: 7, heading_deg: 150, rao_file: generic-100m-vessel.csv}}"]
  - label: sea-state-8-light-compensated
    scenario: ../examples/light-payload-sea-state-4.yaml
    variant: compensated
    set: ["sea_state.wave.sea_state_code=8"]
  - label: sea-state-8-light-uncompensated
    scenario: ../examples/light-payload-sea-state-4.yaml
    variant: uncompensated
    set: ["sea_state.wave.sea_state_code=8"]
  - label: sea-state-8-heavy-compensated
    scenario: heavy-payload
    variant: compensated
    set: ["ship_motion=sea_state", "sea_state={source: wave_spectrum, components: 200, wave: {sea_state_code: 8, heading_deg: 150, rao_file: generic-100m-vessel.csv}}"]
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
