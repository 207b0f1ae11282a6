"""Benchmark: recorder write throughput vs the lockstep graph's message rate.

Writes the messages of the graph's default topics (``bag_topics.TOPICS``, pre-serialized
CDR, what the recorder receives with raw subscriptions) through the recorder's rosbags
Writer path, for both storages, and compares with the message rate of a lockstep graph
run (one message per topic per sample at the steps/s measured by bench_graph.py; pass
it with --steps-per-s).

    python benchmarks/bench_recorder.py [--messages 200000] [--steps-per-s 7900] [--json]
"""

import argparse
import json
from pathlib import Path
import tempfile
import time

from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import get_typestore, Stores

from flexarm_ros.nodes.recorder import TOPICS


def main() -> None:
    """Measure and print."""
    ap = argparse.ArgumentParser()
    ap.add_argument('--messages', type=int, default=200000)
    ap.add_argument('--steps-per-s', type=float, default=7900.0)
    ap.add_argument('--json', action='store_true')
    args = ap.parse_args()
    ts = get_typestore(Stores.ROS2_JAZZY)
    js = ts.types['sensor_msgs/msg/JointState']
    header = ts.types['std_msgs/msg/Header']
    stamp = ts.types['builtin_interfaces/msg/Time']
    import numpy as np
    msg = js(header=header(stamp=stamp(sec=1, nanosec=2), frame_id=''),
             name=['motor', 'tip'], position=np.array([0.1, 0.2]),
             velocity=np.array([0.0, 0.0]), effort=np.array([0.0, 0.0]))
    raw = ts.serialize_cdr(msg, 'sensor_msgs/msg/JointState')
    out = {}
    for plugin in (StoragePlugin.MCAP, StoragePlugin.SQLITE3):
        with tempfile.TemporaryDirectory() as d:
            w = Writer(Path(d) / 'bag', version=9, storage_plugin=plugin)
            w.open()
            conns = [w.add_connection(f'/flexarm/{t}', 'sensor_msgs/msg/JointState',
                                      typestore=ts) for t in TOPICS if t != '/clock']
            t0 = time.perf_counter()
            for i in range(args.messages):
                w.write(conns[i % len(conns)], i, raw)
            w.close()
            rate = args.messages / (time.perf_counter() - t0)
        out[f'{plugin.name.lower()}_messages_per_s'] = rate
    graph_rate = len(TOPICS) * args.steps_per_s      # one message per topic per sample
    out['graph_lockstep_messages_per_s'] = graph_rate
    for k in ('mcap', 'sqlite3'):
        out[f'{k}_headroom'] = out[f'{k}_messages_per_s'] / graph_rate
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        for k, v in out.items():
            print(f'{k:34s} {v:.4g}')


if __name__ == '__main__':
    main()
