"""The reference loop of bench_graph.py: ROS-NOTES' 3-hop lockstep loop of bare rclpy nodes.

``python benchmarks/hop_loop.py a|b|c N``: a publishes JointState on ``h1`` and waits for
the Float64 on ``h3`` before the next sample; b turns ``h1`` into WrenchStamped on ``h2``,
c ``h2`` into Float64 on ``h3`` (EventsExecutor, reliable QoS, depth 50, as the graph).  a
prints the steps/s of samples 1..N, then the three end.
"""

import sys
import time

from geometry_msgs.msg import WrenchStamped
import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

QOS = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)


def main() -> None:
    """Run one hop."""
    role, n = sys.argv[1], int(sys.argv[2])
    rclpy.init()
    node = rclpy.create_node(f'hop_{role}')
    ex = EventsExecutor()
    ex.add_node(node)
    state = {'answer': False, 'done': False}
    if role == 'b':
        pub = node.create_publisher(WrenchStamped, 'h2', QOS)

        def on_h1(msg: JointState) -> None:
            out = WrenchStamped()
            out.header.stamp = msg.header.stamp
            out.wrench.torque.z = msg.position[0]
            pub.publish(out)
        node.create_subscription(JointState, 'h1', on_h1, QOS)
    elif role == 'c':
        pub3 = node.create_publisher(Float64, 'h3', QOS)

        def on_h2(msg: WrenchStamped) -> None:
            pub3.publish(Float64(data=msg.wrench.torque.z))
        node.create_subscription(WrenchStamped, 'h2', on_h2, QOS)
    else:
        pub1 = node.create_publisher(JointState, 'h1', QOS)
        sub = node.create_subscription(Float64, 'h3',
                                       lambda m: state.__setitem__('answer', True), QOS)
        while pub1.get_subscription_count() < 1 or sub.get_publisher_count() < 1:
            ex.spin_once(timeout_sec=0.05)
        end = time.monotonic() + 1.0
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.05)
        t1 = 0.0
        for k in range(n + 1):
            if k == 1:
                t1 = time.monotonic()
            msg = JointState()
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(k * 2_000_000, 10 ** 9)
            msg.name = ['motor']
            msg.position = [float(k)]
            state['answer'] = False
            pub1.publish(msg)
            sent = time.monotonic()
            while not state['answer']:
                ex.spin_once(timeout_sec=0.01)
                if k == 0 and time.monotonic() - sent > 0.5:
                    pub1.publish(msg)                  # a late match: sample 0 again
                    sent = time.monotonic()
        print(n / (time.monotonic() - t1), flush=True)
        state['done'] = True
    try:
        while rclpy.ok() and not state['done']:
            ex.spin_once(timeout_sec=0.1)
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
