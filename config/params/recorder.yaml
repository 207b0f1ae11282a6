# recorder parameters (ros2 run flexarm_ros recorder --ros-args --params-file THIS)
/**:
  ros__parameters:
    bag_path: flexarm_bag      # bag directory (must not exist yet)
    storage: mcap              # mcap | sqlite3
    compression: zstd          # MCAP chunk compression: zstd | none
    # topics: the flexarm topics of the namespace and /clock by default
