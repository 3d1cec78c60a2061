# Manipulator parameters: Garretson (2005), Appendix A.
# Every number of the thesis used by the code lives here (or in the other files
# of this folder), with its table. Readings of damaged OCR text are explained in
# docs/model.md and marked `reading:` below.
#
# Units: metres, kilograms, degrees (converted to radians by the loader).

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

# Named poses. Pose A (Sec. 4.3.1/4.3.2: "extended horizontally, joint 5 at a
# 30 deg angle"); the other joints are our reading (docs/model.md): q2 = -90 deg
# makes the boom horizontal, q3 = 1.1 m is mid-range, q4 = 90 deg makes the
# joint-5 axis vertical.
poses:
  - {name: A, q: [0.0, -90.0, 1.1, 90.0, 30.0, 0.0]}   # deg, deg, m, deg, deg, deg

# Physical constants used throughout (Eq. 4.1-4.2 use 9.81 m/s^2).
gravity_m_s2: 9.81
lb_to_kg: 0.45359237

# Joint speed limits, deg/s (m/s for joint 3). NOT GIVEN BY THE THESIS: our
# choice (docs/model.md, "Input checks"), used to reject commands the joints
# cannot follow. Joints 4-6 (direct drive): the speed at which Eq. 3.10's
# friction (Table C.2 as read, friction.yaml) leaves the motor no net torque at
# any torque, (1 + sigma1 v)(sigma3 + 2 sqrt(sigma2 sigma4)) = 1, rounded down.
# Joints 1-3 (screws): an assumed motor top speed of 3000 rpm (typical of AC
# servo motors) through the assumed transmissions of friction.yaml (joint
# ratio N = 942 for joints 1-2, 3142 rad/m for joint 3).
joint_speed_limits:
  source: "assumption: joints 4-6 from Eq. 3.10 / Table C.2 (reading); joints 1-3 from 3000 rpm motors and the assumed transmissions"
  values: [19.0, 19.0, 0.100, 34.7, 34.6, 34.6]
