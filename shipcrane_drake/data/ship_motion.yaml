# Worst-case ship motions: Garretson (2005), Sec. 4.3.5, Tables 4.6-4.7, Eq. 4.1-4.2.
source: "Tables 4.6, 4.7"
# Table 4.6: base rotations (sinusoids about the base origin).
pitch_amplitude_deg: 2.0
pitch_period_s: 10.5
roll_amplitude_deg: 13.0
roll_period_s: 20.8
# Table 4.7: translational accelerations, amplitudes in g, in base coordinates
# (Eq. 4.1: x longitudinal, y transverse, z vertical).
longitudinal_amplitude_g: 0.078
transverse_amplitude_g: 0.144
vertical_amplitude_g: 0.354
acceleration_period_s: 20.8
