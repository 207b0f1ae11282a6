# plant_sim: the parameters sim.launch.yaml and rig.launch.yaml load for it before their
# arguments (which win over these).  Also: ros2 run flexarm_ros plant_sim --ros-args
# --params-file THIS.  What the scenario gives (platform, payload, gains) is its default;
# a value set here overrides the scenario's.  Platform, model, payload, noise, duration and the
# limit_* trips come from the scenario (and the launch arguments).
/**:
  ros__parameters:
    watchdog_timeout: 0.5      # s without a manual motor_command -> 0 V
    settle_time: 2.0           # s after the start handshake
    record_samples: 1800000    # samples a record (record_path) keeps, the newest
    cpu_affinity: ''           # e.g. '1': pin the node's threads to CPU 1
    # limit_motor_angle: 6.283  # rad: the e-stop's limits (default: the platform's)
