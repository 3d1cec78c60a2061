# Fault magnitudes of `shipcrane faults`: OUR CHOICES, the thesis gives no
# sensor data (docs/model.md, "Sensor and model faults"). Each entry is the
# `faults:` section of a scenario (schema: shipcrane_drake/config/faults.py); the
# study runs the main variant of each listed Chapter 4 scenario under each
# (ship-motion: the light task on the moving deck, compensated, where the
# base-sensor faults matter most).

studies: [heavy-payload, light-payload, resolution, repeatability, ship-motion]

faults:
  - name: none
    description: "no fault (the reference row)"
    faults: {}
  - name: encoder
    description: "14-bit joint encoders (0.022 deg), 0.5 count rms noise; joint 3: 50 um linear scale, 25 um rms"
    faults:
      seed: 11
      encoder: {resolution_deg: 0.02197265625, resolution_m: 5.0e-5, noise_deg: 0.010986328125, noise_m: 2.5e-5}
  - name: load-cell-noise-bias
    description: "load cells: 100 N rms noise, bias +200 / +500 / +100 N (about 0.25 % of full scale)"
    faults:
      seed: 12
      load_cells: {noise_n: 100.0, bias_n: [200.0, 500.0, 100.0]}
  - name: load-cell-lost
    description: "joint 2 load cell lost at t = 2 s (reads 0 N), detected after 5 ms; Sec. 3.7 fall-back to the Table C.1 model"
    faults:
      load_cells: {dropout_joints: [2], dropout_s: [2.0, .inf], detection_delay_s: 0.005, fallback: true}
  - name: load-cell-lost-no-fallback
    description: "the same loss, no fall-back: the torque loop keeps the 0 N reading"
    faults:
      load_cells: {dropout_joints: [2], dropout_s: [2.0, .inf], detection_delay_s: 0.005, fallback: false}
  - name: base-sensors
    description: "inclinometers: bias +0.1 / -0.1 deg, 0.02 deg rms; accelerometer: bias [0.02, -0.02, 0.05] m/s^2, 0.05 m/s^2 rms"
    faults:
      seed: 13
      base_sensors: {tilt_noise_deg: 0.02, tilt_bias_deg: [0.1, -0.1], acceleration_noise_m_s2: 0.05,
                     acceleration_bias_m_s2: [0.02, -0.02, 0.05]}
  - name: payload-mass-plus-10
    description: "the gravity model's payload 10 % heavier than the real one"
    faults:
      payload_model: {mass_error: 0.10}
  - name: payload-mass-minus-10
    description: "the gravity model's payload 10 % lighter than the real one"
    faults:
      payload_model: {mass_error: -0.10}
  - name: wind
    description: "wind 12 m/s (Beaufort 6) along world +y with 2 m/s rms gusts (3 s), 1 m^2, Cd 1.05: 93 N mean on the payload"
    faults:
      seed: 14
      wind: {mean_speed_m_s: 12.0, gust_std_m_s: 2.0, gust_time_constant_s: 3.0, direction_deg: 90.0,
             area_m2: 1.0, drag_coefficient: 1.05}
  - name: friction-drift
    description: "plant friction magnitudes ramp to 1.5x over the first 30 s (Sec. 1.2.1), the controllers not told"
    faults:
      friction_drift: {final_scale: 1.5, start_s: 0.0, end_s: 30.0}
