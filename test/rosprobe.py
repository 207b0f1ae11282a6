"""A listening rclpy node in the test process.

A listening rclpy node in the test process: tests wait for what the graph does, not for
fixed sleeps (a loaded machine starts node processes seconds later than an idle one).
"""

import time

import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy

from flexarm_ros.graph.domains import localhost_env


def isolated_env(monkeypatch, domain):
    """Environment of a test's ROS processes.

    Environment of a test's ROS processes: the module's reserved ``domain`` on
    localhost only; the test process itself (its Probe) joins it too.
    """
    env = localhost_env(domain)
    for key in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE'):
        monkeypatch.setenv(key, env[key])
    return env


class Probe:
    """One node of the test process in namespace ``ns``; ``close()`` ends it."""

    def __init__(self, ns='/flexarm', name='test_probe'):
        rclpy.init()
        self.node = rclpy.create_node(name, namespace=ns)

    def collect(self, msg_type, topic, qos=None, field='data'):
        """A list that receives ``msg.<field>`` (or the message if field is None)."""
        out = []
        qos = qos or QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)

        def cb(msg):
            out.append(msg if field is None else getattr(msg, field))
        self.node.create_subscription(msg_type, topic, cb, qos)
        return out

    def spin_until(self, condition, timeout, alive=()):
        """Spin until ``condition()``; False on timeout or when a process in ``alive`` ends."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            rclpy.spin_once(self.node, timeout_sec=0.05)
            if condition():
                return True
            if any(p.poll() is not None for p in alive):
                return bool(condition())
        return False

    def spin_for(self, seconds):
        """Spin (receive) for ``seconds``."""
        self.spin_until(lambda: False, seconds)

    def reset_after_latched_trip(self, diags, status_name, service, hold=1.5):
        """Check a divergence trip stays latched ``hold`` s, then clear it with ``service``.

        Every status ``status_name`` in ``diags`` (a collected DiagnosticArray list) during
        the hold is ERROR; the std_srvs/Trigger ``service`` then answers
        ``cleared: divergence ...``.
        """
        from diagnostic_msgs.msg import DiagnosticStatus
        from std_srvs.srv import Trigger
        n = len(diags)
        self.spin_for(hold)
        later = [st for arr in diags[n:] for st in arr.status if st.name == status_name]
        assert later and all(st.level == DiagnosticStatus.ERROR for st in later)
        cli = self.node.create_client(Trigger, service)
        assert cli.wait_for_service(timeout_sec=20)
        fut = cli.call_async(Trigger.Request())
        assert self.spin_until(fut.done, 20)
        assert fut.result().success and fut.result().message.startswith('cleared: divergence')

    def subscribers(self, topic):
        """Number of subscriptions to ``topic`` (relative to the probe's namespace)."""
        return self.node.count_subscribers(self.node.resolve_topic_name(topic))

    def close(self):
        """Destroy the node and shut rclpy down."""
        self.node.destroy_node()
        rclpy.try_shutdown()


def nonzero_count(values):
    """Number of non-zero entries in a list of floats."""
    return sum(1 for v in values if v != 0.0)
