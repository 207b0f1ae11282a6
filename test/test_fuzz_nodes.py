"""Every node survives every message its topics can carry (hypothesis-generated).

The nodes are built in this process (real rclpy nodes on a private domain); generated
messages go to their subscription callbacks in arrival order, the callbacks run as the
executor would run them.  After each example: every node is alive (no callback raised),
every value it published is finite, and its bad-input counters equal the count the test
makes by its own reading of the messages it sent.
"""

import math

from geometry_msgs.msg import WrenchStamped
from hypothesis import given, HealthCheck, settings, strategies as st
import pytest
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

rclpy = pytest.importorskip('rclpy')

from flexarm_core.control.base import load_plugins  # noqa: E402
from flexarm_core.safety import HoldLast, INPUT_BOUND  # noqa: E402
from flexarm_ros.nodes.controller import ControllerNode  # noqa: E402
from flexarm_ros.nodes.payload_estimator import PayloadEstimatorNode  # noqa: E402
from flexarm_ros.nodes.strain_torque_estimator import StrainTorqueEstimator  # noqa: E402
from flexarm_ros.nodes.trajectory_server import TrajectoryServer  # noqa: E402

KINDS = tuple(sorted(load_plugins()))        # every registered kind (the built-in ones here)
values = st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                   st.sampled_from([0.0, 1e-3, -0.5, 0.06, 1e300, math.nan, math.inf]),
                   st.floats(-2.0, 2.0))
names = st.lists(st.sampled_from(['motor', 'tip', 'tip_d34', 'x', '']), max_size=4)
arrays = st.lists(values, max_size=4)
stamps = st.integers(min_value=0, max_value=3)     # sample k (stamp k * 2 ms): joins complete


@st.composite
def joint_states(draw, joints):
    """Well-formed for ``joints`` half of the time (with any values), anything otherwise."""
    msg = JointState()
    k = draw(stamps)
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(k * 2_000_000, 1_000_000_000)
    if draw(st.booleans()):
        n = len(joints)
        msg.name = list(joints)
        msg.position = draw(st.lists(values, min_size=n, max_size=n))
        msg.velocity = draw(st.lists(values, min_size=n, max_size=n))
        msg.effort = draw(st.lists(values, min_size=n, max_size=n))
    else:
        msg.name = draw(names)
        msg.position, msg.velocity, msg.effort = draw(arrays), draw(arrays), draw(arrays)
    return msg


@st.composite
def wrenches(draw):
    msg = WrenchStamped()
    k = draw(stamps)
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(k * 2_000_000, 1_000_000_000)
    msg.wrench.torque.z = draw(values)
    return msg


events = st.lists(st.one_of(st.tuples(st.just('js'), joint_states(['motor'])),
                            st.tuples(st.just('ref'), joint_states(['tip', 'tip_d34'])),
                            st.tuples(st.just('g'), wrenches()),
                            st.tuples(st.just('payload'), values)), max_size=120)


def _good(x):
    return isinstance(x, float) and math.isfinite(x) and abs(x) <= INPUT_BOUND


def _motor(msg):
    """The test's own reading: the motor position, or None when the message is bad."""
    n = list(msg.name)
    if n.count('motor') != 1 or len(msg.position) != len(n):
        return None
    x = float(msg.position[n.index('motor')])
    return x if _good(x) else None


def _ref(msg):
    n = list(msg.name)
    if n.count('tip') != 1 or len(msg.position) != len(n) or \
            len(msg.velocity) not in (0, len(n)) or len(msg.effort) not in (0, len(n)):
        return None
    vals = [msg.position[n.index('tip')]]
    vals += [msg.velocity[n.index('tip')]] if msg.velocity else []
    vals += [msg.effort[n.index('tip')]] if msg.effort else []
    if 'tip_d34' in n:
        vals += [msg.position[n.index('tip_d34')]]
        vals += [msg.velocity[n.index('tip_d34')]] if msg.velocity else []
    return vals if all(_good(float(v)) for v in vals) else None


class Expect:
    """Counts of bad input (and samples skipped before a first good value) per topic."""

    def __init__(self):
        self.counts = {}
        self.seen = set()

    def refused(self, topic):
        self.counts[topic] = self.counts.get(topic, 0) + 1

    def take(self, topic, name, good):
        if good:
            self.seen.add(name)
            return
        self.counts[topic] = self.counts.get(topic, 0) + 1
        if name not in self.seen:
            self.counts[topic] += 1                    # ... and the sample skipped


def _by_topic(counts):
    out = {}
    for key, n in counts.items():
        topic = key.split(':')[0]
        out[topic] = out.get(topic, 0) + n
    return out


@pytest.fixture(scope='module')
def nodes(ros_domain):
    import os
    os.environ['ROS_DOMAIN_ID'] = str(ros_domain)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    rclpy.init()
    built = {f'{k}_controller': ControllerNode(k) for k in KINDS}
    built['strain_torque_estimator'] = StrainTorqueEstimator()
    built['payload_estimator'] = PayloadEstimatorNode()
    built['trajectory_server'] = TrajectoryServer()
    out = {}                          # every value published, per node
    for name, node in built.items():
        if name.endswith('_controller'):        # offer motor_command as the matched graph does
            node.pub = node.create_publisher(JointState, 'motor_command/stamped', 10)
        out[name] = []
        for pub in list(node.publishers):
            original = pub.publish

            def publish(msg, _orig=original, _name=name):
                _orig(msg)
                out[_name].append(msg)
            pub.publish = publish
    yield built, out
    for node in built.values():
        getattr(node, 'close', lambda: None)()
        node.destroy_node()
    rclpy.try_shutdown()


def _key(msg):
    """The stamp of a generated message (ns), None for one without a header."""
    head = getattr(msg, 'header', None)
    return None if head is None else head.stamp.sec * 1_000_000_000 + head.stamp.nanosec


def _finite(msg):
    if isinstance(msg, Float64):
        return math.isfinite(msg.data)
    if isinstance(msg, WrenchStamped):
        return math.isfinite(msg.wrench.torque.z)
    if isinstance(msg, JointState):
        return all(math.isfinite(v) for v in (*msg.position, *msg.velocity, *msg.effort))
    return True


@settings(max_examples=60, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(events)
def test_generated_messages_never_kill_a_node_nor_reach_an_output_unfinite(nodes, evs):
    built, out = nodes
    expect = {name: Expect() for name in built}
    for node in built.values():                  # a fresh count and hold for this example
        if hasattr(node, 'inputs_bad'):
            node.inputs_bad.counts.clear()
            node.inputs_bad.hold = HoldLast()
    for v in out.values():
        v.clear()
    for node in built.values():                  # every example starts a new run
        if hasattr(node, 'join'):
            node.join.restart()
        if hasattr(node, '_last'):
            node._last = None
    for kind, msg in evs:
        for name, node in built.items():
            ctrl = name.endswith('_controller')
            # a stamp before the newest sample is refused and counted, nothing else
            key = _key(msg)
            joined = ctrl or name == 'payload_estimator'
            if key is not None and joined and kind in ('js', 'g', 'ref') and \
                    node.join.old(key) and (kind != 'ref' or ctrl) and \
                    (kind != 'js' or isinstance(msg, JointState)):
                topic = {'js': 'joint_states', 'g': 'coupling_torque', 'ref': 'reference'}[kind]
                getattr(node, {'js': '_on_js', 'g': '_on_g', 'ref': '_on_ref'}[kind])(msg)
                expect[name].refused(topic)
                continue
            if key is not None and name == 'strain_torque_estimator' and kind == 'g' and \
                    node._last is not None and key < node._last[0]:
                node._on_raw(msg)
                expect[name].refused('strain_gauge/raw')
                continue
            if kind == 'js' and isinstance(msg, JointState):
                if ctrl or name in ('payload_estimator', 'strain_torque_estimator'):
                    node._on_js(msg)
                    expect[name].take('joint_states', 'm', _motor(msg) is not None)
                elif name == 'trajectory_server':
                    node._on_js(msg)
            elif kind == 'ref' and isinstance(msg, JointState) and ctrl:
                node._on_ref(msg)
                expect[name].take('reference', 'r', _ref(msg) is not None)
            elif kind == 'g' and isinstance(msg, WrenchStamped):
                if ctrl or name == 'payload_estimator':
                    node._on_g(msg)
                    expect[name].take('coupling_torque', 'g', _good(msg.wrench.torque.z))
                elif name == 'strain_torque_estimator':
                    node._on_raw(msg)
                    expect[name].take('strain_gauge/raw', 'raw', _good(msg.wrench.torque.z))
            elif kind == 'payload' and isinstance(msg, float):
                f = Float64()
                f.data = msg
                if name == 'adaptive_controller':
                    node._on_payload(f)
                    if not (math.isfinite(msg) and 0 < msg <= 100.0):
                        expect[name].counts['payload'] = \
                            expect[name].counts.get('payload', 0) + 1
                elif name == 'trajectory_server':
                    node._on_goal(f)
    for name, node in built.items():
        assert all(_finite(m) for m in out[name]), name
        if hasattr(node, 'inputs_bad'):
            got = _by_topic(node.inputs_bad.counts)
            got.pop('motor_command/stamped', None)    # a non-finite command computed: none
            assert got == expect[name].counts, name


@pytest.fixture(scope='module')
def plant(nodes):
    from rclpy.parameter import Parameter
    from flexarm_ros.nodes.plant_sim import PlantSim
    node = PlantSim(parameter_overrides=[Parameter('mode', value='realtime')])
    yield node
    node.destroy_node()


# per sample: commands (offset of the answered sample from the present one, volts,
# well-formed) arriving before the plant applies its next voltage
commands = st.lists(st.tuples(st.integers(-6, 2), values, st.booleans()), max_size=3)


@settings(max_examples=80, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(st.lists(commands, min_size=1, max_size=30))
def test_generated_commands_reach_the_motor_only_finite_in_range_and_within_the_age(
        plant, steps):
    plant._on_reset()                  # this example's commands only (tagged with its key)
    limit, v_max = plant.deadline.limit, plant.guard.v_max
    sent = []                          # (sample answered, volts) of the readable commands
    for cmds in steps:
        plant.publish_sample()
        k = plant.k
        for offset, volts, readable in cmds:
            j = max(k + offset, 0)
            msg = JointState(name=['motor'] if readable else ['x'], effort=[volts])
            msg.header.frame_id = plant._reset_key
            stamp = divmod(j * 2_000_000, 1_000_000_000)
            msg.header.stamp.sec, msg.header.stamp.nanosec = stamp
            plant._on_stamped(msg)
            if readable:
                sent.append((j, volts))
        v = plant.advance(plant.drive())
        # what reaches the motor: finite, within +-v_max, and either 0 V or a command sent
        # in this example answering a sample at most `limit` before this one (clipped)
        assert math.isfinite(v) and abs(v) <= v_max
        assert v == 0.0 or any(0 <= k - j <= limit and math.isfinite(e) and
                               max(-v_max, min(v_max, e)) == v for j, e in sent), (v, sent)
