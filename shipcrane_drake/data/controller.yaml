# Controller parameters: Garretson (2005), Chapter 2-3 and Appendix B.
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
