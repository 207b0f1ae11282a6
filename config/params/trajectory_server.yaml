/**:
  ros__parameters:
    scenario: ""
    t_f: 1.0                  # s
    alpha: 0.0                # rad/s^2, 0 = use rule
    delta: 0.0                # rad/s^4, 0 = use rule
    rule: max-accel           # min-accel | max-accel | min-snap | centre | min-energy | min-energy-motor
    vt: 0.0                   # V, 0 = 60 % of the command range
