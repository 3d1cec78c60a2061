# Simulated joint friction: Garretson (2005), Sec. 3.4 and Appendix C, plus the
# transmission data that the thesis does not give (our assumptions, marked).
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
