# Physical constants (not the arm's): Eq. 4.1-4.2 use 9.81 m/s^2; 1 lb = 0.45359237 kg (exact).
gravity_m_s2: 9.81
lb_to_kg: 0.45359237
