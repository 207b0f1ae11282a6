# The simulated arm with a chosen controller.
#
#   ros2 launch flexarm_ros sim.launch.yaml controller:=robust          (a ROS 2 install)
#   flexarm launch flexarm_ros sim.launch.yaml controller:=robust       (here, no ros2cli)
#   flexarm launch flexarm_ros sim.launch.yaml mode:=lockstep record_path:=run.npz
#
# controller: open_loop | pid | robust | adaptive | wave | shaped | lqr.  The plant publishes /clock; every
# other node runs on it (use_sim_time).  In lockstep the graph reproduces `flexarm simulate`
# of the scenario and the launch ends with the plant (duration from the scenario).
launch:
- arg: {name: controller, default: robust, description: 'open_loop | pid | robust | adaptive | wave | shaped | lqr'}
- arg: {name: scenario, default: $(find-pkg-share flexarm_ros)/config/scenarios/robust_carbon.yaml,
        description: 'scenario YAML: platform, payload, model, gains'}
- arg: {name: namespace, default: /flexarm}
- arg: {name: realtime_priority, default: '40', description: 'SCHED_FIFO priority of every node (1-98; 0 = normal scheduling; refused with a warning where not permitted)'}
- arg: {name: mode, default: realtime, description: 'realtime | lockstep'}
- arg: {name: duration, default: '0.0', description: 'run length (s); 0 = until stopped'}
- arg: {name: record_path, default: '', description: npz record of the run ('' = none)}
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
    exec: plant_sim
    namespace: $(var namespace)
    on_exit: shutdown
    param:
    - {name: scenario, value: $(var scenario)}
    - {name: realtime_priority, value: $(var realtime_priority)}
    - {name: mode, value: $(var mode)}
    - {name: duration, value: $(var duration)}
    - {name: record_path, value: $(var record_path)}
    - {name: wait_for_subscribers, value: 2}
