# Sec. 4.3.2: the representative light-payload task (344 lb), A-F.
# The trajectory figure (Fig. 4.6) is lost; rebuilt from the text (docs/studies.md).
name: light-payload
description: "344 lb payload: raise, roll joint 6, turn joints 1 and 5, roll again, raise and shift"
study: "Sec. 4.3.2"
analysis: tracking
thesis_result: light-payload
diagram:
  payload: light
  gains: auto
  start_pose: A
  commands:
    # "raised vertically approximately 0.75 meters (25 inches) in 5 seconds followed by 2 s"
    - {name: A-B, mode: cartesian, duration_s: 5.0, settle_s: 2.0, translation_m: [0.0, 0.0, 0.75]}
    # "Joint 6 is rotated 180 deg under direct joint control in 25 seconds followed by 1 s"
    - {name: B-C, mode: joint, duration_s: 25.0, settle_s: 1.0, joint_delta: [0, 0, 0, 0, 0, 3.141592653589793]}
    # "Joint 5 is rotated 45 deg and joint 1 is rotated simultaneously 15 deg ... (joint 6
    #  is now parallel to the X axis). 9 seconds of motion followed by 1 second"
    #  (+15 deg and +45 deg are the signs that make joint 6's axis parallel to X.)
    - {name: C-D, mode: joint, duration_s: 9.0, settle_s: 1.0, joint_delta: [0.2617993877991494, 0, 0, 0, 0.7853981633974483, 0]}
    # "Joint 6 is rotated 30 deg under direct joint control in 5 seconds followed by 1 s"
    - {name: D-E, mode: joint, duration_s: 5.0, settle_s: 1.0, joint_delta: [0, 0, 0, 0, 0, 0.5235987755982988]}
    # "simultaneously raised 0.33 meters (13 inches) vertically and translated 0.127 meters
    #  (5 inches) laterally under Cartesian control. 5 seconds of motion followed by 2 s"
    - {name: E-F, mode: cartesian, duration_s: 5.0, settle_s: 2.0, translation_m: [0.0, 0.127, 0.33]}
segment_targets:
  - {target: light_all, segments: [A-B, B-C, C-D, D-E, E-F]}
variants:
  - {name: compensated, description: "friction compensation on (the thesis's design)"}
  - {name: model-based, description: "the thesis design plus the model-based feed-forward (M q-ddot_d + C q-dot_d, deck rotation, (KD2 - KD1) velocity; not the thesis)", controller: model_based}
  - {name: no-friction-compensation, description: "torque loops and estimators off", friction_compensation: false}
  - {name: frictionless, description: "plant without joint friction", plant_friction: false}
  - {name: setpoint-weight-1, description: "the thesis design with KD1 = KD2 (Eq. 2.11's derivative set-point weight 1; Tables B.1/B.2 otherwise; not the thesis)", setpoint_weight: one}
