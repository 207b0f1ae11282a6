# container: the loop's nodes of a launch file in one process (sim_container.launch.yaml,
# rig_container.launch.yaml start it).  Also: ros2 run flexarm_ros container --ros-args
# --params-file THIS -p launch_file:=FILE.
/**:
  ros__parameters:
    intra_process: true        # false: every message through DDS
