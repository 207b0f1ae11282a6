# wave_controller: the parameters sim.launch.yaml and rig.launch.yaml load for it before their
# arguments (which win over these).  Also: ros2 run flexarm_ros wave_controller --ros-args
# --params-file THIS.  What the scenario gives (platform, payload, gains) is its default;
# a value set here overrides the scenario's.
/**:
  ros__parameters:
    cpu_affinity: ''           # e.g. '1': pin the node's threads to CPU 1
    # the gains, to override the scenario's (uncomment):
    # mode: force             # absorb | force
