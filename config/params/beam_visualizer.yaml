# beam_visualizer: the parameters sim.launch.yaml and rig.launch.yaml load for it before their
# arguments (which win over these).  Also: ros2 run flexarm_ros beam_visualizer --ros-args
# --params-file THIS.  What the scenario gives (platform, payload, gains) is its default;
# a value set here overrides the scenario's.
/**:
  ros__parameters:
    rate: 30.0                # frames a second of the samples' time (Hz)
    source: sensors           # sensors (encoder + gauge, 2.68) | ground_truth (simulation)
    frame_id: flexarm_base
