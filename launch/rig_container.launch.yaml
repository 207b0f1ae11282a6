# rig.launch.yaml with every node of the loop in one process (the `container` executable), as
# ros2_control runs its loop: per-sample messages handed over in the process, each node still
# named, with its own parameters, services and topics.
#
#   ros2 launch flexarm_ros rig_container.launch.yaml controller:=robust
#   flexarm launch flexarm_ros rig_container.launch.yaml
#
# The arguments are rig.launch.yaml's; the container ends with the bridge's run.
launch:
- arg: {name: controller, default: adaptive, description: 'a controller kind (docs/controllers.md)'}
- arg: {name: port, default: 'tcp://127.0.0.1:5600', description: 'serial device, pty or tcp://host:port'}
- arg: {name: scenario, default: $(find-pkg-share flexarm_ros)/config/scenarios/adaptive_carbon.yaml}
- arg: {name: namespace, default: /flexarm}
- arg: {name: realtime_priority, default: '40', description: 'SCHED_FIFO priority of the container (1-98; 0 = normal scheduling)'}
- arg: {name: use_sim_time, default: 'true'}
- arg: {name: play_scenario, default: 'false', description: "true: play the scenario's reference; false: hold until a goal"}
- arg: {name: rviz, default: 'false', description: 'true: RViz and robot_state_publisher (a ROS 2 install)'}
- arg: {name: urdf, default: $(find-pkg-share flexarm_ros)/config/urdf/carbon_fibre.urdf}
- node:
    pkg: flexarm_ros
    exec: container
    namespace: $(var namespace)
    on_exit: shutdown
    param:
    - from: $(find-pkg-share flexarm_ros)/config/params/container.yaml
    - {name: launch_file, value: $(find-pkg-share flexarm_ros)/launch/rig.launch.yaml}
    - name: launch_arguments
      value: ['controller:=$(var controller)', 'port:=$(var port)', 'scenario:=$(var scenario)', 'namespace:=$(var namespace)', 'realtime_priority:=$(var realtime_priority)', 'use_sim_time:=$(var use_sim_time)', 'play_scenario:=$(var play_scenario)', 'rviz:=false']
- node:
    pkg: robot_state_publisher
    exec: robot_state_publisher
    namespace: $(var namespace)
    if: $(var rviz)
    param:
    - {name: robot_description, value: "$(command 'cat $(var urdf)')"}
    - {name: use_sim_time, value: $(var use_sim_time)}
    remap:
    - {from: joint_states, to: beam/joint_states}
- node:
    pkg: rviz2
    exec: rviz2
    if: $(var rviz)
    args: -d $(find-pkg-share flexarm_ros)/config/rviz/flexarm.rviz
    param:
    - {name: use_sim_time, value: $(var use_sim_time)}
