/**:
  ros__parameters:
    scenario: ""
    mode: force               # absorb | force
    a: 0.02
    compensate_coupling: true
    km: thesis
