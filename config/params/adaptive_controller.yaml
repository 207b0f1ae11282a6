/**:
  ros__parameters:
    scenario: ""
    a: 0.02
    compensate_coupling: true
    km: thesis
