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
}
"""Default topics (relative to the namespace) and their types."""
