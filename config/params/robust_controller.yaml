/**:
  ros__parameters:
    scenario: ""
    a: 0.03                   # s, motor loop M(s) = 1/(a s + 1)^2
    beta: 0.04                # s, >= a (4.19)
    mu: 0.85                  # (0, 1) (4.19)
    compensate_coupling: true
    km: thesis
