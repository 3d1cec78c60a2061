# The unknowns of issue 14: every value the thesis leaves to us that can move a
# Chapter 4 number, with its plausible bounds and the reasoning
# (docs/model.md, "Unknowns and their bounds"). The ONE place these bounds are
# written: sweep specs name them (`unknowns: [...]`, scenarios/unknowns.py) and
# `shipcrane calibrate` fits within them. No value the thesis fixes is here
# (scenarios/thesis_fixed.py refuses such a path; tests/test_calibration.py checks).
#
# Fields: path(s) a --set path; distribution uniform | log_uniform | choice;
# low/high (or values/choices); default the documented value (what the runs
# use without an override); studies the bundled scenarios it can move;
# reason, source.

unknowns:
  - name: gear_ratio_r
    path: plant_assumptions.gear_ratio_r
    distribution: log_uniform
    low: 2.5
    high: 10.0
    default: 5.0
    unit: "-"
    studies: [heavy-payload, light-payload, resolution, repeatability, friction-extraction, ship-motion]
    source: "Eq. 3.11 (no r, L given); roller-screw catalogues; data/arms/garretson-2005.yaml joint_speed_limits"
    reason: >-
      The screw ratio rho = 2 pi r / L (L stays 10 mm: only r / L enters the model) sets the
      friction share alpha1 rho of Table C.1 and so the screw efficiency 1 / (1 + alpha1 rho),
      and it is joint 3's joint-to-motor ratio. r in [2.5, 10] gives rho in [1571, 6283] 1/m:
      joint 3 at its 0.1 m/s limit then needs 1500-6000 rpm, the rated speeds of industrial
      servo motors, and the efficiencies are 81-94 % (joints 1-2, alpha1 = 37.4e-6) and
      64-88 % (joint 3, alpha1 = 90e-6), around the 75-90 % that planetary roller-screw
      catalogues give.
  - name: lever_arm_m
    path: plant_assumptions.lever_arm_m
    distribution: log_uniform
    low: 0.15
    high: 0.6
    default: 0.3
    unit: m
    studies: [heavy-payload, light-payload, resolution, repeatability, friction-extraction, ship-motion]
    source: "the linkage of joints 1-2 (not given); data/arms/garretson-2005.yaml joint_speed_limits"
    reason: >-
      Joints 1-2's joint-to-motor ratio is N = rho x lever. At the default rho (3142 1/m) the
      bounds give N in [471, 1885]: a 1500-6000 rpm motor at the joints' 19 deg/s speed limit
      (the default 942 is 3000 rpm). The bounds are independent of r's, so the box's corners
      reach N = 236-3770 (750-12000 rpm): the sweep sees the extremes, the calibration reports
      the N it picks.
  - name: table_c2_sigma3_toward_printed
    path: plant_assumptions.table_c2_sigma3_toward_printed
    distribution: uniform
    low: 0.0
    high: 0.2
    default: 0.0
    unit: "-"
    studies: [heavy-payload, light-payload, resolution, repeatability, friction-extraction, ship-motion]
    source: "Table C.2 (sigma3 printed 1.66, read 1.66e-2); shipcrane feasibility; data/sweeps/table-c2-task-feasibility.yaml"
    reason: >-
      Log scale from our reading (0: sigma3 = 1.66e-2) toward the print (1: 1.66, no torque
      moves the joint). The breakaway check (analysis/feasibility.py, heavy payload held at
      pose A) allows s3 up to 0.724 alone, but the thesis's arm also did the heavy task: the
      committed grid table-c2-task-feasibility runs it at ramps 0.1 and 0.25, and joint 4's
      command passes its 26 kN m motor limit (data/arms/garretson-2005.yaml (actuators)) at s3 = 0.3 with
      s4 >= 0.08, and at s3 = 0.2 with s4 >= 0.12. Every grid point of [0, 0.2] x [0, 0.08]
      does the task (sigma3 up to 4.17e-2, 2.5x our reading).
  - name: table_c2_sigma4_toward_printed
    path: plant_assumptions.table_c2_sigma4_toward_printed
    distribution: uniform
    low: 0.0
    high: 0.08
    default: 0.0
    unit: "-"
    studies: [heavy-payload, light-payload, resolution, repeatability, friction-extraction, ship-motion]
    source: "Table C.2 (sigma4 read one decade below the print); shipcrane feasibility; data/sweeps/table-c2-task-feasibility.yaml"
    reason: >-
      Log scale from our reading (0) toward the print (1, ten times larger). The breakaway
      check allows s4 up to 0.530 alone; doing the heavy task within joint 4's motor limit
      (the same grid) allows s4 = 0.16 at s3 = 0, 0.12 at s3 = 0.1 and 0.08 at s3 = 0.2 (sigma4
      x 1.20): the box [0, 0.2] x [0, 0.08] is inside that set.
  - name: profile
    path: plant_assumptions.profile
    distribution: choice
    choices: [trapezoid, cosine]
    default: trapezoid
    unit: "-"
    studies: [heavy-payload, light-payload, resolution, repeatability, friction-extraction, ship-motion]
    source: "Sec. 4.2 (smooth commands; the profile is not given)"
    reason: >-
      The operator's velocity profile of every command segment. The thesis says only that the
      commands are smooth: both a trapezoid and a raised cosine are.
  - name: ramp_fraction
    path: plant_assumptions.ramp_fraction
    distribution: uniform
    low: 0.1
    high: 0.5
    default: 0.25
    unit: "-"
    studies: [heavy-payload, light-payload, resolution, repeatability, friction-extraction, ship-motion]
    source: "Sec. 4.2 (not given)"
    reason: >-
      The part of each segment spent accelerating (and as much decelerating): 0.1 is close to a
      step in speed, which the thesis's "smooth" excludes; 0.5 is a triangle, the smoothest a
      segment of the stated duration can be.
  - name: transition_s
    path: square_wave.transition_s
    distribution: uniform
    low: 0.25
    high: 2.0
    default: 1.0
    unit: s
    studies: [resolution]
    source: "Sec. 4.3.3 (a 0.15 Hz square wave of 1 cm; Fig. 4.9 is lost); Sec. 4.2 (smooth)"
    reason: >-
      The edge time of the resolution test's square wave. Sec. 4.3.3 calls the edges "fast
      corrective motions" of a 0.15 Hz square wave (a half-period of 3.33 s). At 0.25 s a 1 cm
      edge peaks at 5.3 cm/s (trapezoid, ramp 0.25), the fastest speed the thesis commands
      (Sec. 4.3.4's 5 cm/s); at 2.0 s the edge takes 60 % of the half-period and 1.33 s are
      left to settle.
  - name: repeatability_seed
    path: repeatability.seed
    distribution: choice
    values: [4304, 1, 2, 3, 4, 5, 6, 7, 8, 9]
    default: 4304
    unit: "-"
    studies: [repeatability]
    source: "Sec. 4.3.4 (25 random moves; their directions and distances are not given)"
    reason: >-
      Which 25 random moves. Sec. 4.3.4 fixes their statistics: a mean departure of 8.6 cm, a
      peak speed of 5 cm/s and 2 s of settling (thesis-fixed: repeatability.mean_departure_m,
      peak_speed_m_s, settle_s), not the draw. Our spread (each distance uniform in 0.5-1.5 of
      the mean) is code, not an option.
  - name: pose_a_q3_m
    path: plant_assumptions.pose_a_q3_m
    distribution: uniform
    low: 1.05
    high: 1.11
    default: 1.1
    unit: m
    studies: [heavy-payload, light-payload, resolution, repeatability, friction-extraction, ship-motion]
    source: "Sec. 4.3.1 (pose A gives no q3); Table A.1's joint-3 range along the Sec. 4.3.2 and 4.3.4 paths"
    reason: >-
      Pose A's joint 3 (default 1.1 m). Table A.1 allows [0.921, 1.327] m, but the paths of
      Chapter 4 stay inside Table A.1's joint-3 range (the input checks' kinematic replay) only
      for part of it: the light-payload task (Sec. 4.3.2, and the friction extraction and ship
      motion, which replay it) for q3 in [0.985, 1.11] m; the repeatability test (from the heavy
      task's D) for q3 >= 1.03-1.045 m, depending on the draw (each of the ten draws below
      stays inside from 1.05 m). The heavy task and the square wave stay inside for all of
      Table A.1's range.
