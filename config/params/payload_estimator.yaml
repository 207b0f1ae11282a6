# payload_estimator: the parameters sim.launch.yaml and rig.launch.yaml load for it before their
# arguments (which win over these).  Also: ros2 run flexarm_ros payload_estimator --ros-args
# --params-file THIS.  What the scenario gives (platform, payload, gains) is its default;
# a value set here overrides the scenario's.
/**:
  ros__parameters:
    wf: 10.0                  # rad/s, 0 = no filter (5.36)-(5.37)
    window: 100               # estimates in the acceptance window (5.5.1)
    rule: relative            # relative | printed
    rel_tol: 0.15
    sigma_m: 0.001            # kg, printed rule
    beam_correction: false
    cpu_affinity: ''
