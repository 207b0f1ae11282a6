"""recorder: writes the flexarm topics to a rosbag2 bag with the rosbags library.

Subscribes (raw CDR, no decode/re-encode) to ``topics`` (default: every flexarm topic of
its namespace and ``/clock``) and writes them to ``bag_path`` (MCAP by default, with zstd
chunk compression; metadata version 9 as rosbag2 on Jazzy; ``storage: sqlite3`` on
request).  The bag is closed, complete
and readable when the node stops, by Ctrl-C (SIGINT) or SIGTERM.  ``~/status``
(std_msgs/String, latched) carries the messages written per topic as JSON, twice a second
while they change.  On a real ROS install
``ros2 bag record`` works as well.
"""

from __future__ import annotations

import json
from pathlib import Path
import time
from typing import Any

from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import get_typestore, Stores
from std_msgs.msg import String

from flexarm_ros.bag.topics import TOPICS
from flexarm_ros.common import declare_value, FlexarmNode, LATCHED, spin_node, steady_timer

OTHER_TOPICS = {
    '/diagnostics': 'diagnostic_msgs/msg/DiagnosticArray',
}
"""Topics the recorder knows the type of, recorded when ``topics`` names them."""

PY_TYPES = {
    'sensor_msgs/msg/JointState': ('sensor_msgs.msg', 'JointState'),
    'geometry_msgs/msg/WrenchStamped': ('geometry_msgs.msg', 'WrenchStamped'),
    'std_msgs/msg/Float64': ('std_msgs.msg', 'Float64'),
    'rosgraph_msgs/msg/Clock': ('rosgraph_msgs.msg', 'Clock'),
    'std_msgs/msg/String': ('std_msgs.msg', 'String'),
    'diagnostic_msgs/msg/DiagnosticArray': ('diagnostic_msgs.msg', 'DiagnosticArray'),
    'visualization_msgs/msg/MarkerArray': ('visualization_msgs.msg', 'MarkerArray'),
}


RECORDER_DEPTH = 20000
"""Messages per topic the recorder's subscriptions hold while the bag writing catches up."""


class Recorder(FlexarmNode):
    """rosbag2 writer node."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('recorder', **kwargs)
        self.path = Path(declare_value(self, 'bag_path', 'flexarm_bag', 'bag directory '
                                       '(must not exist)', read_only=True))
        storage = declare_value(self, 'storage', 'mcap', 'mcap | sqlite3', read_only=True)
        topics = declare_value(self, 'topics', list(TOPICS), 'topics to record (relative '
                               'names resolve in the namespace)', read_only=True)
        scenario = declare_value(self, 'scenario', '', 'scenario YAML, noted in the bag '
                                 'metadata for flexarm analyze', read_only=True)
        if storage not in ('mcap', 'sqlite3'):
            raise ValueError(f"storage must be 'mcap' or 'sqlite3', got {storage!r}")
        plugin = StoragePlugin.MCAP if storage == 'mcap' else StoragePlugin.SQLITE3
        compression = declare_value(self, 'compression', 'zstd' if storage == 'mcap' else 'none',
                                    'MCAP chunk compression: zstd | none', read_only=True)
        self.writer = Writer(self.path, version=9, storage_plugin=plugin)
        if compression == 'zstd' and storage == 'mcap':
            from rosbags.rosbag2.enums import CompressionFormat, CompressionMode
            self.writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        if scenario:
            self.writer.set_custom_data('flexarm.scenario', str(Path(scenario).resolve()))
        self.writer.open()
        self.declared()
        self.typestore = get_typestore(Stores.ROS2_JAZZY)
        self.counts: dict[str, int] = {}
        # ~/status: the messages written so far per topic (JSON), latched, twice a second
        # while they change (a caller can tell when a run's messages are all in the bag, and
        # that the node is up and spinning: the first report comes from the executor)
        self.pub_status = self.create_publisher(String, '~/status', LATCHED)
        self._reported: dict[str, int] | None = None
        steady_timer(self, 0.5, self._report)
        # a deep reader queue: DDS takes the messages in as they come and the writing here
        # may lag (a single-process lockstep run publishes ~8e4 messages/s) without losing any
        # for 40 s at 500 Hz; the writers keep 1000 samples for a reader that lags in DDS
        rel = QoSProfile(depth=RECORDER_DEPTH, reliability=ReliabilityPolicy.RELIABLE)
        import importlib
        for topic in topics:
            msgtype = (TOPICS.get(topic) or TOPICS.get(topic.lstrip('/'))
                       or OTHER_TOPICS.get(topic))
            if msgtype is None:
                self.get_logger().error(f'unknown type for topic {topic!r}: skipped')
                continue
            mod, cls = PY_TYPES[msgtype]
            pytype = getattr(importlib.import_module(mod), cls)
            name = self.resolve_topic_name(topic)
            conn = self.writer.add_connection(name, msgtype, typestore=self.typestore)
            qos = LATCHED if name.endswith('/payload') else rel
            self.create_subscription(pytype, topic, self._make_cb(conn, name), qos, raw=True)
            self.counts[name] = 0

    def _report(self) -> None:
        if self.counts != self._reported:
            # sqlite3: commit what is written (rosbags commits only at close), so a killed
            # recorder loses at most this half second; MCAP closes its own chunks (1 MiB)
            conn = getattr(getattr(self.writer, 'storage', None), 'conn', None)
            if conn is not None:
                conn.commit()
            self._reported = dict(self.counts)
            self.pub_status.publish(String(data=json.dumps(self._reported)))

    def _make_cb(self, conn: Any, name: str) -> Any:
        def cb(raw: bytes) -> None:
            self.writer.write(conn, time.time_ns(), raw)
            self.counts[name] += 1
        return cb

    def close(self) -> None:
        """Close the bag (metadata written)."""
        if self.writer is not None:
            self.writer.close()
            self.writer = None
            self.get_logger().info(f'bag {self.path} closed: '
                                   + ', '.join(f'{k} {v}' for k, v in self.counts.items()))


def main(args: list[str] | None = None) -> int:
    """Entry point of ``recorder``."""
    return spin_node(Recorder, args)
