/**:
  ros__parameters:
    scenario: ""
    q_tip: 1000.0             # weight of the tip error (1/rad^2)
    q_deflection: 1000.0      # weight of theta_m - theta_t (1/rad^2)
    q_velocity: 1.0           # weight of theta_m' (s^2/rad^2)
    r: 1.0                    # weight of V (1/V^2)
    process_noise: 0.01       # Kalman: V^2 on the input
    tip_noise: 0.0001         # Kalman: (m/s)^2 on the tip velocity per sample
    gauge_std: 0.0            # Kalman: N m; 0: the scenario's gauge noise
    design_payload: 0.0       # kg; 0: the scenario's payload
    q_integral: 0.0           # weight of the integral of the tip error (1/(rad^2 s^2)); 0: none
    km: thesis
