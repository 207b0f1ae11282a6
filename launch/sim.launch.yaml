# The simulated arm with a chosen controller.
#
#   ros2 launch flexarm_ros sim.launch.yaml controller:=robust          (a ROS 2 install)
#   ros2 launch flexarm_ros sim.launch.yaml controller:=adaptive rviz:=true
#   flexarm launch flexarm_ros sim.launch.yaml mode:=lockstep record_path:=run.npz
#
# controller: open_loop | pid | robust | adaptive | wave | shaped | lqr.  Each node loads
# config/params/<executable>.yaml first, then the arguments below.  The plant publishes
# /clock; every other node runs on it (use_sim_time).  In lockstep the graph reproduces
# `flexarm simulate` of the scenario and the launch ends with the plant.  beam_visualizer
# draws the beam (beam/markers, beam/joint_states); rviz:=true adds robot_state_publisher
# and RViz (not on PyPI: a ROS 2 install).
launch:
- arg: {name: controller, default: robust, description: 'a controller kind: open_loop | pid | robust | adaptive | wave | shaped | lqr | motor_pd, or a plugin''s (docs/controllers.md)'}
- arg: {name: scenario, default: $(find-pkg-share flexarm_ros)/config/scenarios/robust_carbon.yaml,
        description: 'scenario YAML: platform, payload, model, gains'}
- arg: {name: namespace, default: /flexarm}
- arg: {name: realtime_priority, default: '40', description: 'SCHED_FIFO priority of every node (1-98; 0 = normal scheduling; where refused, the plant or bridge warns once and every node runs at the normal priority)'}
- arg: {name: mode, default: realtime, description: 'realtime | lockstep'}
- arg: {name: duration, default: '0.0', description: 'run length (s); 0 = until stopped'}
- arg: {name: record_path, default: '', description: npz record of the run ('' = none)}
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
    exec: plant_sim
    namespace: $(var namespace)
    on_exit: shutdown
    param:
    - from: $(find-pkg-share flexarm_ros)/config/params/plant_sim.yaml
    - {name: scenario, value: $(var scenario)}
    - {name: realtime_priority, value: $(var realtime_priority)}
    - {name: mode, value: $(var mode)}
    - {name: duration, value: $(var duration)}
    - {name: record_path, value: $(var record_path)}
    - {name: wait_for_subscribers, value: 2}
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
