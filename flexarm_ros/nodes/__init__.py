"""The flexarm rclpy nodes (thin wrappers over flexarm_core)."""
