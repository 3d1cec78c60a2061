# Actuator limits and runaway bounds: OUR CHOICE, the thesis gives none
# (docs/model.md, "Runaway stops"). Read by shipcrane_drake/model/parameters.py.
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
