# The real rig (or `flexarm rig-emulator`) through hardware_bridge, with a chosen controller.
#
#   ros2 launch flexarm_ros rig.launch.yaml port:=/dev/ttyUSB0 controller:=adaptive
#   flexarm rig-emulator config/scenarios/adaptive_carbon.yaml --tcp 5600 &
#   flexarm launch flexarm_ros rig.launch.yaml port:=tcp://127.0.0.1:5600
#
# Each node loads config/params/<executable>.yaml first, then the arguments below.  The
# bridge publishes /clock from the rig's sample counter; every node runs on it.
# beam_visualizer draws the beam the sensors imply; rviz:=true adds robot_state_publisher
# and RViz (a ROS 2 install).
launch:
- arg: {name: controller, default: adaptive, description: 'a controller kind: open_loop | pid | robust | adaptive | wave | shaped | lqr | motor_pd, or a plugin''s (docs/controllers.md)'}
- arg: {name: port, default: 'tcp://127.0.0.1:5600', description: 'serial device, pty or tcp://host:port'}
- arg: {name: scenario, default: $(find-pkg-share flexarm_ros)/config/scenarios/adaptive_carbon.yaml}
- arg: {name: namespace, default: /flexarm}
- arg: {name: realtime_priority, default: '40', description: 'SCHED_FIFO priority of every node (1-98; 0 = normal scheduling; where refused, the plant or bridge warns once and every node runs at the normal priority)'}
- arg: {name: use_sim_time, default: 'true'}
- arg: {name: play_scenario, default: 'false', description: "true: play the scenario's reference (lockstep runs); false: hold until a goal"}
- arg: {name: rviz, default: 'false', description: 'true: RViz with config/rviz/flexarm.rviz and robot_state_publisher with the URDF (a ROS 2 install)'}
- arg: {name: urdf, default: $(find-pkg-share flexarm_ros)/config/urdf/carbon_fibre.urdf, description: 'the arm URDF for robot_state_publisher (config/urdf/<platform>.urdf)'}
- node:
    pkg: flexarm_ros
    exec: strain_torque_estimator
    namespace: $(var namespace)
    param:
    - from: $(find-pkg-share flexarm_ros)/config/params/strain_torque_estimator.yaml
    - {name: scenario, value: $(var scenario)}
    - {name: realtime_priority, value: $(var realtime_priority)}
    - {name: use_sim_time, value: $(var use_sim_time)}
- node:
    pkg: flexarm_ros
    exec: payload_estimator
    namespace: $(var namespace)
    param:
    - from: $(find-pkg-share flexarm_ros)/config/params/payload_estimator.yaml
    - {name: scenario, value: $(var scenario)}
    - {name: realtime_priority, value: $(var realtime_priority)}
    - {name: use_sim_time, value: $(var use_sim_time)}
- node:
    pkg: flexarm_ros
    exec: trajectory_server
    namespace: $(var namespace)
    param:
    - from: $(find-pkg-share flexarm_ros)/config/params/trajectory_server.yaml
    - {name: scenario, value: $(var scenario)}
    - {name: realtime_priority, value: $(var realtime_priority)}
    - {name: play_scenario, value: $(var play_scenario)}
    - {name: use_sim_time, value: $(var use_sim_time)}
- node:
    pkg: flexarm_ros
    exec: controller
    name: $(var controller)_controller
    namespace: $(var namespace)
    param:
    - from: $(find-pkg-share flexarm_ros)/config/params/controller.yaml
    - {name: kind, value: $(var controller)}
    - {name: scenario, value: $(var scenario)}
    - {name: realtime_priority, value: $(var realtime_priority)}
    - {name: use_sim_time, value: $(var use_sim_time)}
- node:
    pkg: flexarm_ros
    exec: hardware_bridge
    namespace: $(var namespace)
    on_exit: shutdown
    param:
    - from: $(find-pkg-share flexarm_ros)/config/params/hardware_bridge.yaml
    - {name: port, value: $(var port)}
    - {name: scenario, value: $(var scenario)}
    - {name: realtime_priority, value: $(var realtime_priority)}
- node:
    pkg: flexarm_ros
    exec: beam_visualizer
    namespace: $(var namespace)
    param:
    - from: $(find-pkg-share flexarm_ros)/config/params/beam_visualizer.yaml
    - {name: scenario, value: $(var scenario)}
    - {name: use_sim_time, value: $(var use_sim_time)}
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
