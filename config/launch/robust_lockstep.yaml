# `flexarm launch config/launch/robust_lockstep.yaml [--single-process]`: the lockstep graph
# of the robust controller on the carbon-fibre arm (config/scenarios/robust_carbon.yaml).
namespace: /flexarm
nodes:
  - node: strain_torque_estimator
    parameters: {scenario: config/scenarios/robust_carbon.yaml}
  - node: payload_estimator
    parameters: {scenario: config/scenarios/robust_carbon.yaml}
  - node: trajectory_server
    parameters: {scenario: config/scenarios/robust_carbon.yaml}
  - node: robust_controller
    parameters: {scenario: config/scenarios/robust_carbon.yaml}
  - node: plant_sim
    main: true
    parameters: {scenario: config/scenarios/robust_carbon.yaml, wait_for_subscribers: 2,
                 record_path: demo-output/robust_lockstep.npz}
