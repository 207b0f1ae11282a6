/**:
  ros__parameters:
    scenario: ""
    shaper: zvd               # zv | zvd | zvdd | ei
    frequency: 0.0            # Hz; 0: the closed-loop mode at design_payload
    damping: 0.0              # damping ratio of the mode (with frequency > 0)
    vtol: 0.05                # EI: tolerated residual vibration
    design_payload: 0.0       # kg; 0: the scenario's payload
    a: 0.02
    compensate_coupling: true
    km: thesis
