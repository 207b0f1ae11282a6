/**:
  ros__parameters:
    scenario: ""
    a: 0.02                   # s, motor loop M(s) = 1/(a s + 1)^2
    beta: 0.026               # s, >= a (4.19)
    mu: 0.6                   # (0, 1) (4.19)
    compensate_coupling: true
    km: thesis
