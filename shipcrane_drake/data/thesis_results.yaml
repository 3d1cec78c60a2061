# Targets and results of Garretson (2005), Chapter 4, for comparison.
# Lengths in metres, angles in degrees, errors in percent.

targets:
  # Table 4.1: heavy-payload task.
  heavy_a_to_e: {source: "Table 4.1", translational_m: 0.025, orientation_deg: 5.0}
  heavy_insertion: {source: "Table 4.1", translational_m: 0.010, orientation_deg: 1.0}
  # Table 4.3: light-payload task, all motions.
  light_all: {source: "Table 4.3", translational_m: 0.025, orientation_deg: 5.0}
  # Sec. 4.3.3: "a reasonable amount of tracking error (< 3mm)".
  resolution: {source: "Sec. 4.3.3", translational_m: 0.003, orientation_deg: 5.0}
  # Sec. 4.3.4: "the mean position error is less than 3 mm".
  repeatability_mean: {source: "Sec. 4.3.4", translational_m: 0.003, orientation_deg: 5.0}

results:
  # Table 4.2: heavy-payload task.
  heavy-payload:
    source: "Table 4.2"
    peak_translational_m: 0.0228
    mean_translational_m: 0.007
    segment_peaks_m: {A-E: 0.0228, E-F: 0.0045}
    peak_orientation_below_deg: 1.0        # Sec. 4.3.1
    uncompensated_segment_ratio: 10.0      # Fig. 4.5, "nearly a factor of 10 in some parts"
    note: "without friction compensation nearly 10x worse in parts (Fig. 4.5); peak orientation error < 1 deg"
  # Table 4.4: light-payload task.
  light-payload:
    source: "Table 4.4"
    peak_translational_m: 0.0152
    mean_translational_m: 0.0032
    joint6_peak_error_deg: 1.04            # Sec. 4.3.2
    note: "peak joint error 1.04 deg (joint 6)"
  resolution:
    source: "Sec. 4.3.3"
    peak_translational_m: 0.003
    uncompensated_unresponsive: true       # Sec. 4.3.3, "virtually unresponsive"
    note: "< 3 mm with compensation; without it 'virtually unresponsive'"
  # Table 4.5: repeatability (25 moves; without compensation the first 15).
  repeatability:
    source: "Table 4.5"
    max_final_error_m: 0.0043
    mean_final_error_m: 0.0022
    max_final_error_uncompensated_m: 0.0837
    mean_final_error_uncompensated_m: 0.0288
  ship-motion:
    source: "Sec. 4.3.5"
    note: "uncompensated: peak error nearly doubled; compensated: virtually identical to no ship motion"
    uncompensated_peak_ratio: 2.0
  # Table 4.8: extracted friction model of joint 6.
  friction-extraction:
    source: "Table 4.8"
    mean_percent_error: 0.44
    target_percent_error: 1.0   # "better than 99% accuracy" (Sec. 4.3.6)
