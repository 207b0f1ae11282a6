"""The flexarm topics a bag holds, and their types (no ROS import: offline writers use it).

The recorder records these by default; ``flexarm simulate --bag`` writes them (all but the
payload estimator's).
"""

TOPICS = {
    'joint_states': 'sensor_msgs/msg/JointState',
    'strain_gauge/raw': 'geometry_msgs/msg/WrenchStamped',
    'ground_truth/joint_states': 'sensor_msgs/msg/JointState',
    'coupling_torque': 'geometry_msgs/msg/WrenchStamped',
    'tip/joint_states': 'sensor_msgs/msg/JointState',
    'reference': 'sensor_msgs/msg/JointState',
    'motor_command/stamped': 'sensor_msgs/msg/JointState',
    'motor_command': 'std_msgs/msg/Float64',
    'motor_command/applied': 'std_msgs/msg/Float64',
    'motor_command/applied_stamped': 'sensor_msgs/msg/JointState',
    'payload': 'std_msgs/msg/Float64',
    'payload/std': 'std_msgs/msg/Float64',
    '/clock': 'rosgraph_msgs/msg/Clock',
    'beam/markers': 'visualization_msgs/msg/MarkerArray',
}
"""Default topics (relative to the namespace) and their types."""

MEANING = {
    'joint_states': 'joint `motor`: the encoder angle (rad, link side)',
    'strain_gauge/raw': "the gauge amplifier's output (V) in `torque.z`, frame `strain_gauge` "
                        '(the raw reading, calibrated by strain_torque_estimator)',
    'ground_truth/joint_states': 'simulation only: `motor`, `tip` angles (rad) and rates '
                                 '(rad/s), `motor` effort = the true coupling torque (N m)',
    'coupling_torque': 'the coupling torque at the beam root (N m) in `torque.z`, frame '
                       '`beam_root`',
    'tip/joint_states': 'joint `tip`: the tip angle the gauge implies (2.68) (rad)',
    'reference': "joint `tip`: position, velocity, effort = theta, theta', theta'' (rad, "
                 "rad/s, rad/s^2); joint `tip_d34`: position, velocity = theta''', "
                 "theta'''' (rad/s^3, rad/s^4); joint `motor` with an inversion",
    'motor_command/stamped': 'joint `motor`, effort = the command (V), stamped with the sample '
                             'it answers',
    'motor_command': 'a manual command (V), with the watchdog',
    'motor_command/applied': 'the volts applied (V)',
    'motor_command/applied_stamped': 'joint `motor`, effort = the volts applied over '
                                     '[t_k, t_k + T) (V), stamped t_k',
    'motor_command/deadline': "the command delay the controller's loop tolerates (samples)",
    'payload': 'the accepted payload estimate (kg)',
    'payload/std': "the estimate's standard deviation over its window (kg)",
    '/clock': "the plant's (or the rig's) sample time",
    'run_events': "JSON `{run, event, sample, time, position}`: a run's start or a reset, "
                  'where the arm is (rad)',
    'goal': 'a goal angle (rad)',
    'goal/stamped': 'joint `tip` position = the goal (rad); stamp = the latest start (ROS time)',
    'reference/status': 'the answer to a goal: `accepted: ...` or `refused: ...`',
    'beam/markers': 'the deflected beam (m), frame `flexarm_base`',
    'beam/joint_states': "the URDF's joints `motor`, `beam_1` .. `beam_10` (rad)",
    '~/status': "JSON: the node's state (gains and tolerated delay, or messages per topic)",
    '/diagnostics': "the node's tasks, as diagnostic_updater publishes them",
}
"""What each topic carries, in the units of its fields (docs/nodes.md is generated with it)."""
