"""flexarm_ros: rclpy nodes over flexarm_core and the ``flexarm`` command line."""
