/**:
  ros__parameters:
    scenario: ""
    a: 0.00888
    inversion: system         # none | beam | system
    compensate_coupling: true
    km: thesis
