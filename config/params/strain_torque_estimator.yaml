# strain_torque_estimator: the parameters sim.launch.yaml and rig.launch.yaml load for it before their
# arguments (which win over these).  Also: ros2 run flexarm_ros strain_torque_estimator --ros-args
# --params-file THIS.  What the scenario gives (platform, payload, gains) is its default;
# a value set here overrides the scenario's.
/**:
  ros__parameters:
    # gain (V per N m), offset (V) and stiffness (N m/rad) default to the scenario's
    # platform (carbon-fibre rig: 7.9418 V per N m, c = 1.5865 N m/rad); set them for a
    # real rig, or run the ~/tare service at rest for the offset.
    tare_samples: 100
    lowpass_cutoff: 0.0       # rad/s, first-order low-pass on the torque; 0 = off
    cpu_affinity: ''
