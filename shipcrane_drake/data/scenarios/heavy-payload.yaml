# Sec. 4.3.1: the representative heavy-payload task (3000 lb), A-F.
# The trajectory figure (Fig. 4.2) is lost; rebuilt from the text (docs/studies.md):
# base coordinates: x along the boom at pose A, y lateral, z up.
name: heavy-payload
description: "3000 lb payload: reposition from A, turn joint 5, then insert (E-F)"
study: "Sec. 4.3.1"
analysis: tracking
thesis_result: heavy-payload
diagram:
  payload: heavy
  gains: auto
  start_pose: A
  # A-B's 0.1 m lowering takes joint 2 from pose A's -95 deg (Table A.1's limit) to -95.12 deg at
  # the very end of the move (kinematic replay): the IK holds joint 2 at its limit and the last
  # ~0.1 mm of the lowering is lost. The thesis gives pose A only as "extended horizontally";
  # which q3 (and so q2) it means is for the calibration of pose A (issue 14) to decide.
  allow_joint_limit_stops: true
  commands:
    # "Payload is lowered approximately 0.1 meters vertically in 2 seconds."
    - {name: A-B, mode: cartesian, duration_s: 2.0, translation_m: [0.0, 0.0, -0.1]}
    # "translated diagonally up and to the side (approximately 0.6 meters total).
    #  8 seconds of motion followed by 2 seconds of settling time." 45 deg up/sideways.
    - {name: B-C, mode: cartesian, duration_s: 8.0, settle_s: 2.0, translation_m: [0.0, 0.4243, 0.4243]}
    # "Joint 5 is rotated 60 deg (axis of joints 4 and 6 are now perpendicular)." A joint move of +60 deg:
    # B-C's Cartesian move keeps the tool's orientation, which takes q5 from 30 deg at A to 15 deg at C,
    # so C-D turns it 15 -> 75 deg (a kinematic replay; the thesis gives q5 at A only).
    - {name: C-D, mode: joint, duration_s: 8.0, settle_s: 2.0, joint_delta: [0, 0, 0, 0, 1.0471975511965976, 0]}
    # "translated laterally 0.127 meters (5 inches) in 4 seconds and then raised
    #  vertically 0.102 meters (4 inches) in 4 seconds followed by 2 seconds of settling"
    - {name: D-E lateral, mode: cartesian, duration_s: 4.0, translation_m: [0.0, 0.127, 0.0]}
    - {name: D-E raise, mode: cartesian, duration_s: 4.0, settle_s: 2.0, translation_m: [0.0, 0.0, 0.102]}
    # "raised an additional 0.025 meters (1 inch) vertically. 5 seconds of motion
    #  followed by 4 seconds of settling time." The insertion.
    - {name: E-F, mode: cartesian, duration_s: 5.0, settle_s: 4.0, translation_m: [0.0, 0.0, 0.025]}
segment_targets:
  - {target: heavy_a_to_e, segments: [A-B, B-C, C-D, D-E lateral, D-E raise]}
  - {target: heavy_insertion, segments: [E-F]}
variants:
  - {name: compensated, description: "friction compensation on (the thesis's design)"}
  - {name: model-based, description: "the thesis design plus the model-based feed-forward (M q-ddot_d + C q-dot_d, deck rotation, (KD2 - KD1) velocity; not the thesis)", controller: model_based}
  - {name: no-friction-compensation, description: "torque loops and estimators off", friction_compensation: false}
  - {name: frictionless, description: "plant without joint friction", plant_friction: false}
  - {name: setpoint-weight-1, description: "the thesis design with KD1 = KD2 (Eq. 2.11's derivative set-point weight 1; Tables B.1/B.2 otherwise; not the thesis)", setpoint_weight: one}
  # The operator's hand noise (not the thesis: Sec. 4.2 takes the commands smooth; our choice of spectrum,
  # docs/model.md "Set-point weight 1"): 1 cm/s rms per axis, white through a 2 Hz first-order low-pass,
  # on the translational command while a Cartesian segment moves. The same draw (seed) for both designs.
  - {name: joystick-noise, description: "the thesis design with a noisy joystick (1 cm/s rms, 2 Hz; not the thesis)", joystick_noise: {rms_m_s: 0.01, bandwidth_hz: 2.0, seed: 1}}
  - {name: setpoint-weight-1-joystick-noise, description: "KD1 = KD2 with the same noisy joystick (not the thesis)", setpoint_weight: one, joystick_noise: {rms_m_s: 0.01, bandwidth_hz: 2.0, seed: 1}}
