/**:
  ros__parameters:
    scenario: ""
    a: 0.02
    kp: -0.7963               # Table 5.6 at 60.82 g
    kv: 0.07447
    ki: 0.0
    compensate_coupling: true
    km: thesis
