# The arm of Garretson (2005): a 6-DOF heavy-lift manipulator (5 revolute joints and the
# prismatic arm extension, joint 3), Appendices A-C. Every number of the thesis that describes
# the arm lives here, beside its table; what the thesis leaves open is marked as our assumption
# and explained in docs/model.md. The format is described in docs/arms.md.
#
# Units: metres, kilograms, seconds; angles in degrees (converted to radians by the loader).
name: garretson-2005
description: "The thesis's heavy-lift manipulator (Garretson 2005, Appendix A): RRPRRR, screw-driven joints 1-3 with load cells, direct-drive joints 4-6"
source: "Garretson (2005), High-Precision Position Control of a Heavy-Lift Manipulator in a Dynamic Environment, MIT; Appendices A-C"

# ---------------------------------------------------------------------------
# Kinematics and inertia: Appendix A
# ---------------------------------------------------------------------------
# Readings of damaged OCR text are explained in docs/model.md and marked `reading:` below.

# Table A.1: standard Denavit-Hartenberg parameters [Niku 2001],
# T_i = Rz(theta_i + q_i) Tz(d_i) Tx(a_i) Rx(alpha_i) for a revolute joint,
# T_i = Rz(theta_i) Tz(q_i) Tx(a_i) Rx(alpha_i) for the prismatic joint 3.
dh:
  source: "Table A.1"
  rows:
    - {joint: 1, axis_name: "Base yaw",      alpha_deg: 90,  a_m: 0.1651, theta_deg: 0, d_m: 0.0,    prismatic: false, lower: -180.0, upper: 180.0}  # reading: "note 1" lost; -180..180 deg
    - {joint: 2, axis_name: "Base pitch",    alpha_deg: -90, a_m: 0.2951, theta_deg: 0, d_m: 0.0,    prismatic: false, lower: -95.0,  upper: -25.0}
    - {joint: 3, axis_name: "Arm extension", alpha_deg: 90,  a_m: 0.0444, theta_deg: 0, d_m: 0.0,    prismatic: true,  lower: 0.921,  upper: 1.327}  # d3 is the joint variable (m)
    - {joint: 4, axis_name: "End pitch",     alpha_deg: -90, a_m: 0.3239, theta_deg: 0, d_m: 0.0,    prismatic: false, lower: 10.0,   upper: 105.0}
    - {joint: 5, axis_name: "End yaw",       alpha_deg: 90,  a_m: 0.0,    theta_deg: 0, d_m: 0.3810, prismatic: false, lower: -120.0, upper: 120.0}
    - {joint: 6, axis_name: "Roll",          alpha_deg: 0,   a_m: 0.0,    theta_deg: 0, d_m: 0.0,    prismatic: false, lower: -45.0,  upper: 225.0}  # a6 comes from `tools`
  # Table A.1 gives two rows for link 6: the tool length a6 depends on the payload.
  tools:
    - {name: standard, a6_m: 0.5080, max_payload_lb: 1500.0}   # "Roll (up to 1500 lb payload)"
    - {name: heavy,    a6_m: 0.3810, max_payload_lb: 3000.0}   # "Roll (1500 to 3000 lb load)"

# Table A.2: link inertial parameters, in link i's DH frame; inertia about the
# COM, axes parallel to DH frame i (reading, see docs/model.md). Products are
# tensor entries: I = [[Ixx, Ixy, Ixz], [Ixy, Iyy, Iyz], [Ixz, Iyz, Izz]].
links:
  source: "Table A.2"
  rows:
    - link: 1
      mass_kg: 42.024
      com_m: [-0.002, -0.104, 0.0]
      inertia_kgm2: {ixx: 0.907, iyy: 0.329, izz: 0.995, ixy: -0.236, iyz: 0.0, ixz: 0.0}
      as_printed: "42.024 002 104 0 0.907 0.329 0.995 -0.236 0 0"
    - link: 2
      mass_kg: 42.034
      com_m: [-0.092, -0.104, 0.262]   # reading: "104 0" is one entry, -0.1040
      inertia_kgm2: {ixx: 17.456, iyy: 16.76, izz: 8.12, ixy: -0.230, iyz: -0.033, ixz: -0.771}
      as_printed: "42.034 092 104 0 0.262 17.456 16.76 8.12 -0.230 033 771"
    - link: 3
      mass_kg: 193.711
      com_m: [-0.023, -0.292, 0.202]
      inertia_kgm2: {ixx: 21.307, iyy: 4.814, izz: 20.464, ixy: -1.034, iyz: -0.012, ixz: -0.001}
      as_printed: "193.711 -0.023 -0.292 0.202 21.307 4.814 20.464 -1.034 012 001"
    - link: 4                           # printed row label "3 4"
      mass_kg: 137.217
      com_m: [-0.023, 0.0, 0.011]
      inertia_kgm2: {ixx: 2.018, iyy: 4.551, izz: 4.595, ixy: 0.0, iyz: 0.0, ixz: -0.262}
      as_printed: "137.217 -0.023 0 0.011 2.018 4.551 4.595 0 0 262"
    - link: 5
      mass_kg: 140.268
      com_m: [0.0, -0.143, 0.011]
      inertia_kgm2: {ixx: 5.016, iyy: 1.73, izz: 5.072, ixy: 0.0, iyz: 0.0, ixz: 0.0}
      as_printed: "140.268 0 143 0.011 5.016 1.73 5.072 0 0 0"
    - link: 6
      mass_kg: 191.266
      com_m: [-0.427, -0.018, 0.0]
      inertia_kgm2: {ixx: 16.2, iyy: 21.245, izz: 6.302, ixy: 0.883, iyz: 0.0, ixz: 0.0}
      as_printed: "191.266 427 018 0 16.2 21.245 6.302 0.883 0 0"

# Table A.3: payloads, in the coordinate system of link 6 (DH frame 6, whose
# origin is the end-effector); inertia about the payload's COM.
payloads:
  source: "Table A.3"
  rows:
    - name: heavy
      mass_kg: 1360.78
      com_m: [-0.127, 0.2286, 0.0]
      inertia_kgm2: {ixx: 927.0, iyy: 927.0, izz: 42.0, ixy: 0.0, iyz: 0.0, ixz: 0.0}
    - name: light
      mass_kg: 156.0
      com_m: [0.0, 0.2667, 0.0]
      inertia_kgm2: {ixx: 130.0, iyy: 130.0, izz: 0.7, ixy: 0.0, iyz: 0.0, ixz: 0.0}
  # Sec. 2.2: "Payloads for this manipulator range in mass from 0 - 3000 lbs."
  max_payload_lb: 3000.0
  max_payload_source: "Sec. 2.2"

# Named poses. Pose A (Sec. 4.3.1/4.3.2: "extended horizontally, joint 5 at a
# 30 deg angle"); the other joints are our reading (docs/model.md): q2 = -90 deg
# makes the boom horizontal, q3 = 1.1 m is mid-range, q4 = 90 deg makes the
# joint-5 axis vertical.
poses:
  - {name: A, q: [0.0, -90.0, 1.1, 90.0, 30.0, 0.0]}   # deg, deg, m, deg, deg, deg

# Joint speed limits, deg/s (m/s for joint 3). NOT GIVEN BY THE THESIS: our
# choice (docs/model.md, "Input checks"), used to reject commands the joints
# cannot follow. Joints 4-6 (direct drive): the speed at which Eq. 3.10's
# friction (Table C.2 as read, `friction` below) leaves the motor no net torque at
# any torque, (1 + sigma1 v)(sigma3 + 2 sqrt(sigma2 sigma4)) = 1, rounded down.
# Joints 1-3 (screws): an assumed motor top speed of 3000 rpm (typical of AC
# servo motors) through the assumed transmissions of `friction` below (joint
# ratio N = 942 for joints 1-2, 3142 rad/m for joint 3).
joint_speed_limits:
  source: "assumption: joints 4-6 from Eq. 3.10 / Table C.2 (reading); joints 1-3 from 3000 rpm motors and the assumed transmissions"
  values: [19.0, 19.0, 0.100, 34.7, 34.6, 34.6]

# ---------------------------------------------------------------------------
# The controller's structure (Sec. 2.3, 3.5, 3.6): joints 1-3 are screw-driven with load cells and
# run the PI torque loop of Eq. 3.13; joints 4-6 are direct drive without torque sensing and run the
# Friedland-Park estimators of Eq. 3.18-3.20.
# ---------------------------------------------------------------------------
structure:
  torque_loop_joints: [1, 2, 3]
  estimator_joints: [4, 5, 6]

# ---------------------------------------------------------------------------
# Controller: Chapters 2-3 and Appendix B
# ---------------------------------------------------------------------------
controller:
  # Units: kg, m, s, rad (Appendix B: "Units are assumed to be in kilograms,
  # meters, seconds, and radians"). Joint 3 is prismatic: its gains are per metre.

  # Eq. 2.10: the "low-pass derivative" 100 s / (s + 100).
  derivative_filter_rad_s: 100.0

  # Tables B.1 and B.2: PID gains of Eq. 2.11, one value per joint 1..6.
  gain_sets:
    - name: heavy
      source: "Table B.1"
      payload: heavy          # the payload the set was tuned for (Table A.3)
      kp:  [210000, 205000, 66500, 33000, 34000, 6800]
      ki:  [200000, 200000, 66000, 33000, 33000, 6700]
      kd1: [40000, 40000, 13000, 6700, 6700, 1300]
      kd2: [110000, 105000, 34000, 17000, 17500, 3500]
    - name: light
      source: "Table B.2"
      payload: light
      kp:  [215000, 215000, 73000, 36000, 36000, 7300]
      ki:  [300000, 300000, 100000, 50000, 50000, 10000]
      kd1: [44000, 44000, 15500, 7500, 7500, 1580]
      kd2: [79000, 78000, 27000, 13000, 13000, 2700]

  # Table B.3: integral saturation S_i of Eq. 2.12 (limit on K_I * integral), all payloads.
  integral_limits:
    source: "Table B.3"
    values: [3000, 3000, 1000, 500, 500, 100]

  # Table B.4: PI torque-control gains of Eq. 3.13, joints 1-3, all payloads.
  # Dimensionless: motor torque per unit torque error, both at the motor shaft.
  torque_pi:
    source: "Table B.4"
    kp: [2, 2, 2]
    ki: [100, 100, 100]

  # Table B.5: Friedland-Park estimator gains (Eq. 3.18-3.20), joints 4-6.
  friedland_park:
    source: "Table B.5"
    mu: [2, 2, 2]
    k: [500, 300, 400]

# ---------------------------------------------------------------------------
# Joint friction and transmissions: Sec. 3.4, Appendix C, and our assumptions
# ---------------------------------------------------------------------------
friction:
  # The transmission data that the thesis does not give are our assumptions (marked).
  # Units: kg, m, s, rad (Appendix C).

  # Table C.1: static-load-dependent model, Eq. 3.9, joints 1-3. Written at the
  # motor shaft: qdot is the motor speed (rad/s), torques are motor torques (N m),
  # F_load is the axial screw load (N).
  load_dependent:
    source: "Table C.1"
    alpha1: [37.4e-6, 37.4e-6, 90.0e-6]
    alpha2: [0.04, 0.04, 0.04]
    alpha3: [1.0e-4, 1.0e-4, 1.0e-4]
    beta1: [0.6, 0.6, 0.6]
    beta2: [0.4, 0.4, 0.4]
    beta3: [0.1, 0.1, 0.05]

  # Table C.2: torque-dependent model, Eq. 3.10, joints 4-6 (direct drive).
  torque_dependent:
    source: "Table C.2"
    # What the thesis prints. sigma3 = 1.66 makes friction exceed the motor
    # torque at every torque (the joint could never move); with sigma4 as printed
    # joint 4 cannot lift the heavy payload from pose A (docs/model.md).
    as_printed:
      sigma1: [10, 10, 10]
      sigma2: [500, 150, 350]
      sigma3: [1.66, 1.66, 1.66]
      sigma4: [7.8e-5, 2.61e-4, 1.12e-4]
    # Our default reading: sigma3 read as a percentage (1.66e-2), sigma4 one
    # decade smaller (keeps sigma2 * sigma4 equal across the joints).
    reading:
      sigma1: [10, 10, 10]
      sigma2: [500, 150, 350]
      sigma3: [1.66e-2, 1.66e-2, 1.66e-2]
      sigma4: [7.8e-6, 2.61e-5, 1.12e-5]

  # Transmissions of joints 1-3 (Sec. 2.2, Eq. 3.11). NOT GIVEN BY THE THESIS:
  # assumptions of this project (docs/model.md). A motor torque tau_m gives a
  # screw force F = tau_m * 2 pi r / L (Eq. 3.11); joints 1-2 turn by an
  # equivalent lever (joint torque = F * lever), joint 3 is driven directly.
  transmission:
    source: "assumption (thesis gives no r, L or linkage)"
    gear_ratio_r: [5.0, 5.0, 5.0]        # intermediate transmission, motor : screw
    screw_lead_m: [0.010, 0.010, 0.010]  # roller-screw lead L
    lever_arm_m: [0.3, 0.3]              # joints 1-2 only: equivalent lever (m); joint 3's screw force is its joint force

# ---------------------------------------------------------------------------
# Actuator limits and runaway bounds
# ---------------------------------------------------------------------------
actuators:
  # OUR CHOICE, the thesis gives none (docs/model.md, "Runaway stops").
  #
  # motor_torque_limits: the largest command each actuator may be given, in the
  # units of the `tau_motor` signal: motor-shaft N m for joints 1-3 (before the
  # roller-screw transmissions, Sec. 3.5.1), joint N m for the direct-drive
  # joints 4-6. Each is 2x the largest torque that holds the heavy payload
  # (Table A.3, 3000 lb) still anywhere in the Table A.1 joint ranges, on a level
  # base or on a deck tilted up to 13 deg (Sec. 3.3: ship rotations "< 13
  # degrees"), rounded up: the factor 2 leaves room for accelerating the payload
  # and for the friction the controllers compensate. The holding torques
  # (motor side) were found by `analysis.holding_torques.workspace_holding_torques("heavy")`
  # (20000 seeded random poses and tilts):
  #   [12.8, 41.6, 6.25, 12888, 4424, 4475]  (N m; N m; N m; N m; N m; N m)
  # The Chapter 4 studies' largest commands are 37 N m (joint 2) and 13.0 kN m
  # (joint 4), both within the limits.
  motor_torque_limits: [26.0, 84.0, 12.5, 26000.0, 9000.0, 9000.0]

  # Tracking bounds (Chapter 4's worst runs: 8 cm and 9.2 deg, the light-payload
  # task without friction compensation).
  tracking_error_limit_m: 0.25   # end-effector distance from the commanded path, 10x Table 4.1's 2.5 cm
  joint_error_limit_deg: 15.0    # |q_desired - q| of a revolute joint
  joint_error_limit_m: 0.10      # the same for the prismatic joint 3

  # A joint "hits its limit" when it is this far beyond its Table A.1 range
  # (the IK never commands beyond it; overshoot by the tracking error is normal).
  joint_limit_tolerance_deg: 0.5
  joint_limit_tolerance_m: 0.005
