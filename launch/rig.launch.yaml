# The real rig (or `flexarm rig-emulator`) through hardware_bridge, with a chosen controller.
#
#   ros2 launch flexarm_ros rig.launch.yaml port:=/dev/ttyUSB0 controller:=adaptive
#   flexarm rig-emulator config/scenarios/adaptive_carbon.yaml --tcp 5600 &
#   flexarm launch flexarm_ros rig.launch.yaml port:=tcp://127.0.0.1:5600
#
# The bridge publishes /clock from the rig's sample counter; every node runs on it.
launch:
- arg: {name: controller, default: adaptive, description: 'open_loop | pid | robust | adaptive | wave | shaped | lqr'}
- arg: {name: port, default: 'tcp://127.0.0.1:5600', description: 'serial device, pty or tcp://host:port'}
- arg: {name: scenario, default: $(find-pkg-share flexarm_ros)/config/scenarios/adaptive_carbon.yaml}
- arg: {name: namespace, default: /flexarm}
- arg: {name: realtime_priority, default: '40', description: 'SCHED_FIFO priority of every node (1-98; 0 = normal scheduling; refused with a warning where not permitted)'}
- arg: {name: use_sim_time, default: 'true'}
- arg: {name: play_scenario, default: 'false', description: "true: play the scenario's reference (lockstep runs); false: hold until a goal"}
- node:
    pkg: flexarm_ros
    exec: strain_torque_estimator
    namespace: $(var namespace)
    param:
    - {name: scenario, value: $(var scenario)}
    - {name: realtime_priority, value: $(var realtime_priority)}
    - {name: use_sim_time, value: $(var use_sim_time)}
- node:
    pkg: flexarm_ros
    exec: payload_estimator
    namespace: $(var namespace)
    param:
    - {name: scenario, value: $(var scenario)}
    - {name: realtime_priority, value: $(var realtime_priority)}
    - {name: use_sim_time, value: $(var use_sim_time)}
- node:
    pkg: flexarm_ros
    exec: trajectory_server
    namespace: $(var namespace)
    param:
    - {name: scenario, value: $(var scenario)}
    - {name: realtime_priority, value: $(var realtime_priority)}
    - {name: play_scenario, value: $(var play_scenario)}
    - {name: use_sim_time, value: $(var use_sim_time)}
- node:
    pkg: flexarm_ros
    exec: $(var controller)_controller
    namespace: $(var namespace)
    param:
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
