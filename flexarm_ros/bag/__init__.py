"""rosbag2 bags: the topics the graph records, reindexing, simulated bags."""
