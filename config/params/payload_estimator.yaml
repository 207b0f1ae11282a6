/**:
  ros__parameters:
    scenario: ""
    wf: 10.0                  # rad/s, 0 = no filter
    window: 100
    rule: relative            # relative | printed
    rel_tol: 0.15
    sigma_m: 0.001            # kg, printed rule
    beam_correction: false
