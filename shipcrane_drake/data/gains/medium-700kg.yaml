# Joint PID gains of Eq. 2.11 (Kp, KI, KD1, KD2) and Eq. 2.12 limits, joints 1-6;
# units as Tables B.1-B.3 (N m/rad ...; per metre for joint 3).
# Written by `shipcrane gains design` (shipcrane_drake/gains/design.py): pole placement on
# J s^2 (Eq. 2.13) at the pose's J = diag M(q); see docs/model.md "Gain design".
name: medium-700kg
source: shipcrane gains design
payload: 'medium'
payload_mass_kg: 700
pose: 'A'
q: [0, -1.570796327, 1.1, 1.570796327, 0.5235987756, 0]
kp: [232580, 178541, 75478.3, 38625.6, 30215.3, 6100.23]
ki: [297978, 228744, 96701.8, 49486.5, 38711.4, 7815.53]
kd1: [46516, 35708.1, 15095.7, 7725.11, 6043.07, 1220.05]
kd2: [91977.7, 70606.9, 29849.2, 15275.1, 11949.2, 2412.44]
integral_limits: [3000, 3000, 1000, 500, 500, 100]
design:
  zeta: 0.7
  resonance_hz: [7.5, 7.5, 7.5, 7.5, 7.5, 7.5]
  bandwidth_rad_s: [4.712, 4.712, 4.712, 4.712, 4.712, 4.712]
  pole_ratio: 10
  kd1_time_s: 0.2
  derivative_filter: false
  inertia: [4198.31, 3222.84, 1362.46, 697.231, 545.418, 110.115]
