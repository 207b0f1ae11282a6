# plant_sim parameters (ros2 run flexarm_ros plant_sim --ros-args --params-file THIS)
/**:
  ros__parameters:
    scenario: ""               # scenario YAML; "" = config/scenarios/default.yaml
    payload: 0.06082           # kg, changeable at run time (payload-change experiment)
    mode: lockstep             # lockstep | realtime
    duration: 3.0              # s, 0 = run until stopped
    watchdog_timeout: 0.5      # s without a command -> 0 V
    noise_std: 0.0             # N m, gauge noise as coupling torque
    seed: 0
    record_path: ""            # npz of the run, written at the end
    wait_for_subscribers: 2    # lockstep handshake on joint_states
