# trajectory_server: the parameters sim.launch.yaml and rig.launch.yaml load for it before their
# arguments (which win over these).  Also: ros2 run flexarm_ros trajectory_server --ros-args
# --params-file THIS.  What the scenario gives (platform, payload, gains) is its default;
# a value set here overrides the scenario's.
/**:
  ros__parameters:
    t_f: 1.0                  # s
    alpha: 0.0                # rad/s^2, 0 = use rule
    delta: 0.0                # rad/s^4, 0 = use rule
    rule: max-accel           # min-accel | max-accel | min-snap | centre | min-energy | min-energy-motor
    vt: 0.0                   # V, 0 = 60 % of the command range
    max_clock_jump: 1.0       # s
    cpu_affinity: ''
