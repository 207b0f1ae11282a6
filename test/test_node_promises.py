"""What the README promises of single nodes, over real DDS in one process.

Each test builds a node and a probe node in this process on the module's private domain
and spins them together; messages go through DDS.  Expected numbers come from the
definitions the README states (the gauge calibration, a first-order low-pass, (3.6)), not
from the node's code.
"""

import math
from pathlib import Path
import time

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')
from geometry_msgs.msg import WrenchStamped  # noqa: E402, I100
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64, String  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = str(ROOT / 'config' / 'scenarios' / 'robust_carbon.yaml')
REL = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)


class _Graph:
    """A node under test and a probe, spun together."""

    def __init__(self, node_cls, **params):
        from rclpy.parameter import Parameter
        self.ctx = rclpy.context.Context()
        rclpy.init(context=self.ctx)
        self.node = node_cls(context=self.ctx, namespace='/flexarm', parameter_overrides=[
            Parameter(k, value=v) for k, v in {'scenario': SCENARIO, **params}.items()])
        self.probe = rclpy.create_node('probe', namespace='/flexarm', context=self.ctx)
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)
        self.ex.add_node(self.probe)

    def collect(self, msg_type, topic, qos=REL):
        out = []
        self.probe.create_subscription(msg_type, topic, out.append, qos)
        return out

    def spin_until(self, cond, timeout=20.0):
        end = time.monotonic() + timeout
        while not cond() and time.monotonic() < end:
            self.ex.spin_once(timeout_sec=0.01)
        return cond()

    def call(self, srv_type, name, request, timeout=20.0):
        cli = self.probe.create_client(srv_type, name)
        assert cli.wait_for_service(timeout_sec=timeout)
        fut = cli.call_async(request)
        assert self.spin_until(fut.done, timeout)
        return fut.result()

    def close(self):
        self.ex.shutdown()
        self.node.destroy_node()
        self.probe.destroy_node()
        rclpy.try_shutdown(context=self.ctx)


@pytest.fixture()
def graph(env):
    made = []

    def make(node_cls, **params):
        g = _Graph(node_cls, **params)
        made.append(g)
        return g
    yield make
    for g in made:
        g.close()


def _raw(k, volts):
    w = WrenchStamped()
    w.header.stamp.sec, w.header.stamp.nanosec = divmod(k * 2_000_000, 1_000_000_000)
    w.wrench.torque.z = volts
    return w


def _feed(g, pub, out, msgs):
    for i, m in enumerate(msgs):
        assert g.spin_until(lambda: pub.get_subscription_count() >= 1)
        pub.publish(m)
        assert g.spin_until(lambda: len(out) >= i + 1), f'no answer to message {i}'


def test_the_strain_estimator_applies_gain_and_offset_as_the_calibration_defines(graph):
    from flexarm_ros.nodes.strain_torque_estimator import StrainTorqueEstimator
    g = graph(StrainTorqueEstimator, gain=2.0, offset=0.1)
    out = g.collect(WrenchStamped, 'coupling_torque')
    pub = g.probe.create_publisher(WrenchStamped, 'strain_gauge/raw', REL)
    # raw volts = gain x torque + offset: 0.5 V -> 0.2 N m, -0.3 V -> -0.2 N m
    _feed(g, pub, out, [_raw(0, 0.5), _raw(1, -0.3)])
    torques = [m.wrench.torque.z for m in out]
    assert torques == [pytest.approx(0.2, abs=1e-15), pytest.approx(-0.2, abs=1e-15)]
    assert out[0].header.frame_id == 'beam_root'


def test_the_strain_low_pass_has_the_step_response_of_a_first_order_lag(graph):
    from flexarm_ros.nodes.strain_torque_estimator import StrainTorqueEstimator
    w = 50.0                                          # rad/s
    g = graph(StrainTorqueEstimator, gain=1.0, offset=0.0, lowpass_cutoff=w)
    out = g.collect(WrenchStamped, 'coupling_torque')
    pub = g.probe.create_publisher(WrenchStamped, 'strain_gauge/raw', REL)
    _feed(g, pub, out, [_raw(0, 0.0)] + [_raw(k, 1.0) for k in range(1, 41)])
    # 1 - exp(-w t) at the samples t = k T after the step (the lag's exact sampled response)
    for k in range(1, 41):
        assert out[k].wrench.torque.z == pytest.approx(1 - math.exp(-w * 0.002 * k), abs=1e-12)


def test_tare_sets_the_offset_to_the_mean_raw_reading_at_rest(graph):
    from std_srvs.srv import Trigger
    from flexarm_ros.nodes.strain_torque_estimator import StrainTorqueEstimator
    g = graph(StrainTorqueEstimator, gain=2.0, offset=0.0, tare_samples=4)
    out = g.collect(WrenchStamped, 'coupling_torque')
    pub = g.probe.create_publisher(WrenchStamped, 'strain_gauge/raw', REL)
    assert not g.call(Trigger, 'strain_torque_estimator/tare', Trigger.Request()).success
    _feed(g, pub, out, [_raw(k, v) for k, v in enumerate([0.9, 0.31, 0.29, 0.32, 0.28])])
    res = g.call(Trigger, 'strain_torque_estimator/tare', Trigger.Request())
    assert res.success and 'from 4 samples' in res.message       # the last 4 of 5
    assert g.node.get_parameter('offset').value == pytest.approx(0.3, abs=1e-15)
    n = len(out)
    pub.publish(_raw(5, 0.3))
    assert g.spin_until(lambda: len(out) > n)
    assert out[-1].wrench.torque.z == pytest.approx(0.0, abs=1e-15)


class _Texts:
    """The ``data`` of collected String messages, as a list view."""

    def __init__(self, msgs):
        self.msgs = msgs

    def __len__(self):
        return len(self.msgs)

    def __getitem__(self, i):
        return self.msgs[i].data

    def __repr__(self):
        return repr([m.data for m in self.msgs])


def _reference_server(graph, **params):
    from rosgraph_msgs.msg import Clock
    from flexarm_ros.nodes.trajectory_server import TrajectoryServer
    g = graph(TrajectoryServer, play_scenario=True, **params)
    clock = g.probe.create_publisher(Clock, '/clock', REL)
    return g, clock


def _tick(g, clock, refs, k):
    from rosgraph_msgs.msg import Clock
    c = Clock()
    c.clock.sec, c.clock.nanosec = divmod(k * 2_000_000, 1_000_000_000)
    n = len(refs)
    assert g.spin_until(lambda: clock.get_subscription_count() >= 1)
    clock.publish(c)
    assert g.spin_until(lambda: len(refs) > n)
    return refs[-1]


def _announce(g, event, k, position, run='plant'):
    """Publish a plant's run event (``run_events``, latched) and wait until the node has it."""
    import json
    from flexarm_ros.common import LATCHED, RUN_EVENTS
    if not hasattr(g, 'events_pub'):
        g.events_pub = g.probe.create_publisher(String, RUN_EVENTS, LATCHED)
    ev = {'run': run, 'event': event, 'sample': k, 'time': k * 0.002, 'position': position}
    g.events_pub.publish(String(data=json.dumps(ev)))
    assert g.spin_until(lambda: g.node.events.latest == ev)


def _joint_states(k, motor):
    js = JointState(name=['motor'], position=[motor])
    js.header.stamp.sec, js.header.stamp.nanosec = divmod(k * 2_000_000, 1_000_000_000)
    return js


def test_the_hold_is_where_the_plant_says_the_arm_is_never_a_strangers_sample(graph):
    from rosgraph_msgs.msg import Clock
    from flexarm_ros.nodes.trajectory_server import TrajectoryServer
    g = graph(TrajectoryServer)                        # play_scenario false: hold until a goal
    clock = g.probe.create_publisher(Clock, '/clock', REL)
    refs = g.collect(JointState, 'reference')
    stranger = g.probe.create_publisher(JointState, 'joint_states', REL)
    assert g.spin_until(lambda: stranger.get_subscription_count() >= 1)
    # a stranger's sample stamped at the run's start, before and after the plant's start
    # event, then the plant's sample 0: the hold is the event's encoder angle
    stranger.publish(_joint_states(0, 0.5))
    assert g.spin_until(lambda: g.node._js_last is not None)
    assert g.node.reference is None                   # no run announced: nothing held
    _announce(g, 'start', 0, -0.3)
    stranger.publish(_joint_states(0, 0.5))
    g.spin_until(lambda: False, 0.2)
    assert g.node.reference is None
    assert _tick(g, clock, refs, 0).position[0] == -0.3
    assert _tick(g, clock, refs, 1).position[0] == -0.3


def test_a_server_joining_a_run_holds_the_plants_sample_of_a_later_tick(graph):
    from rosgraph_msgs.msg import Clock
    from flexarm_ros.nodes.trajectory_server import TrajectoryServer
    g = graph(TrajectoryServer)
    clock = g.probe.create_publisher(Clock, '/clock', REL)
    refs = g.collect(JointState, 'reference')
    js = g.probe.create_publisher(JointState, 'joint_states', REL)
    _announce(g, 'start', 0, 0.0)                     # the run began long before
    assert g.spin_until(lambda: js.get_subscription_count() >= 1)
    c = Clock()
    c.clock.sec, c.clock.nanosec = divmod(400 * 2_000_000, 1_000_000_000)
    clock.publish(c)                                  # tick 400 ...
    assert g.spin_until(lambda: g.node._now is not None)
    for k, motor in ((0, 0.5), (399, 0.4), (401, 0.6)):   # ... and samples of other ticks
        js.publish(_joint_states(k, motor))
        g.spin_until(lambda: False, 0.1)
    assert g.node.reference is None and not refs
    js.publish(_joint_states(400, 0.2))               # the plant's sample of tick 400
    assert g.spin_until(lambda: g.node.reference is not None)
    assert _tick(g, clock, refs, 401).position[0] == 0.2


@pytest.mark.parametrize('inversion', ['beam', 'system'])
def test_the_reference_carries_the_inverted_motor_reference_3_6_and_3_8(graph, inversion):
    from flexarm_core.platforms import load_platform
    # the scenario's move: 1 rad in 1 s from t = 0.1 s on the (9, 1600) trajectory
    g, clock = _reference_server(graph, inversion=inversion, a=0.02)
    refs = g.collect(JointState, 'reference')
    p = load_platform('carbon_fibre')
    # w0^2 = 3 E Iz / (m l^3) of the scenario's arm (Table 2.5, 60.82 g)
    w2 = 3 * 122.7e9 * 3.017e-12 / (0.06082 * 0.7 ** 3)
    assert p.omega0(0.06082) ** 2 == pytest.approx(w2, rel=1e-12)
    a = 0.02
    moving = 0
    for k in range(40, 600, 7):
        m = _tick(g, clock, refs, k)
        names = list(m.name)
        i, d34, mot = names.index('tip'), names.index('tip_d34'), names.index('motor')
        th, v, acc = m.position[i], m.velocity[i], m.effort[i]
        jerk, snap = m.position[d34], m.velocity[d34]
        moving += v > 0.1
        if inversion == 'beam':                       # (3.6)
            want = th + acc / w2
        else:                                         # (3.8): (1 + a s)^2 (1 + s^2/w0^2)
            want = (th + 2 * a * v + (a * a + 1 / w2) * acc + 2 * a / w2 * jerk
                    + a * a / w2 * snap)
        assert m.position[mot] == pytest.approx(want, rel=1e-12, abs=1e-15)
    assert moving > 40


def test_goals_that_cannot_be_met_are_refused_naming_the_constraint(graph):
    g, clock = _reference_server(graph, t_f=0.05)
    refs = g.collect(JointState, 'reference')
    goal = g.probe.create_publisher(Float64, 'goal', 10)
    answers = g.collect(String, 'reference/status', 10)
    status = _Texts(answers)
    _tick(g, clock, refs, 0)
    assert g.spin_until(lambda: goal.get_subscription_count() >= 1)
    goal.publish(Float64(data=math.nan))
    assert g.spin_until(lambda: len(status) >= 1)
    assert status[0].startswith('refused: goal must be a finite angle')
    # 1 rad in 50 ms: the bang-bang acceleration 4 theta_f / t_f^2 = 1600 rad/s^2 is beyond
    # the carbon arm's material limit (3.26), 10.65 rad/s^2
    goal.publish(Float64(data=2.0))
    # the design runs in the planner process beside the node: ticks go on until it answers
    # (a bound in time, not in ticks: a loaded machine answers fewer ticks a second)
    k, end = 1, time.monotonic() + 120
    while len(status) < 2 and time.monotonic() < end:
        _tick(g, clock, refs, k)
        k += 1
    assert status[1].startswith('refused:') and 'material limit' in status[1], status
    assert '1600 rad/s^2' in status[1]
    assert k > 5              # ticks answered while the planner designed (not in the callback)
    # nothing started: the scenario's move ends on its 1 rad (at 1.1 s); the clock goes on
    # in steps of 0.4 s (the server refuses a forward jump over max_clock_jump, 1 s)
    last = None
    for j in range(k, max(k + 1, 1000), 200):
        last = _tick(g, clock, refs, j)
    assert last.position[0] == 1.0


def test_a_goal_flood_answers_every_goal_and_every_tick_and_the_newest_goal_wins(graph):
    from rosgraph_msgs.msg import Clock
    from flexarm_ros.nodes.trajectory_server import TrajectoryServer
    g = graph(TrajectoryServer)                        # hold until a goal
    clock = g.probe.create_publisher(Clock, '/clock', REL)
    refs = g.collect(JointState, 'reference')
    status = _Texts(g.collect(String, 'reference/status', REL))
    goal = g.probe.create_publisher(Float64, 'goal', REL)
    _announce(g, 'start', 0, 0.0)
    assert _tick(g, clock, refs, 0).position[0] == 0.0
    assert g.spin_until(lambda: goal.get_subscription_count() >= 1)
    # 300 goals, three in ten beyond the material limit (4 rad in 1 s), one per tick: each
    # tick is answered by its reference while the goals come in faster than any design
    targets = [4.0 if i % 10 < 3 else 0.1 + 0.001 * i for i in range(300)]
    k = 0
    for target in targets:
        goal.publish(Float64(data=target))
        k += 1
        _tick(g, clock, refs, k)
    end = time.monotonic() + 120
    while len(status) < len(targets) and time.monotonic() < end:
        k += 1
        _tick(g, clock, refs, k)
    # one answer per goal (the superseded ones refused as such), the newest accepted
    assert len(status) == len(targets), status
    superseded = [s for s in status if s.startswith('refused: superseded by a newer goal')]
    assert len(superseded) >= len(targets) - 10
    assert status[-1].startswith(f'accepted: 0 -> {targets[-1]:.6g} rad'), status[-1]
    # no tick went without its reference: one per tick, in order
    stamps = [round((m.header.stamp.sec + m.header.stamp.nanosec * 1e-9) / 0.002) for m in refs]
    assert stamps == list(range(k + 1))


def _robust_loop(graph):
    """The robust controller in this process, fed one sample at a time.

    Returns ``(g, sample, status, deadline)``; ``sample(k)`` asserts that sample k is
    answered.
    """
    import functools
    from std_msgs.msg import Int32
    from flexarm_ros.common import LATCHED
    from flexarm_ros.nodes.controller import ControllerNode
    g = graph(functools.partial(ControllerNode, 'robust'))
    cmds = g.collect(JointState, 'motor_command/stamped')
    status = g.collect(String, 'robust_controller/status', LATCHED)
    deadline = g.collect(Int32, 'motor_command/deadline', LATCHED)
    pubs = [g.probe.create_publisher(t, n, REL) for t, n in
            ((JointState, 'joint_states'), (WrenchStamped, 'coupling_torque'),
             (JointState, 'reference'))]

    def sample(k):
        sec, ns = divmod(k * 2_000_000, 1_000_000_000)
        js = JointState(name=['motor'], position=[0.0], velocity=[0.0], effort=[0.0])
        ref = JointState(name=['tip'], position=[0.0], velocity=[0.0], effort=[0.0])
        w = WrenchStamped()
        for m in (js, ref, w):
            m.header.stamp.sec, m.header.stamp.nanosec = sec, ns
        n = len(cmds)
        for pub, m in zip(pubs, (js, w, ref)):
            pub.publish(m)
        assert g.spin_until(lambda: len(cmds) > n), f'sample {k} not answered'
    assert g.spin_until(lambda: all(p.get_subscription_count() >= 1 for p in pubs) and
                        deadline)
    g.spin_until(lambda: False, 0.5)                     # the command publisher, matched
    return g, sample, status, deadline


def test_a_gain_change_leaves_the_loop_answering_until_its_margin_and_deadline_take_over(
        graph):
    import json
    from rclpy.parameter import Parameter
    from flexarm_core.deadline import delay_margin
    from flexarm_core.scenario import load_scenario
    g, sample, status, deadline = _robust_loop(graph)
    assert deadline[-1].data == 6                        # robust_carbon's gains (mu 0.6)
    sample(0)
    # mu 0.85 tolerates 4 samples of delay (the core's margin of those gains, found by the
    # loop matrix test in test_deadline): its 0.5-1.5 s search runs beside the loop
    res = g.node.set_parameters([Parameter('mu', value=0.85)])[0]
    assert res.successful, res.reason
    k = 1
    end = time.monotonic() + 120
    while not status and time.monotonic() < end:     # published with the new gains
        sample(k)                     # every sample answered meanwhile, by the gains in force
        k += 1
    assert json.loads(status[-1].data)['mu'] == 0.85
    assert k > 5, k                   # the loop went on while the margin was computed
    assert g.spin_until(lambda: deadline[-1].data == 4)
    want = delay_margin(load_scenario(SCENARIO, ['controller.mu=0.85']), d_max=20).samples
    assert deadline[-1].data == want
    assert json.loads(status[-1].data)['tolerated_delay'] == 4


def test_a_gain_storm_answers_every_sample_and_every_set_and_the_newest_gains_win(graph):
    import json
    from rclpy.parameter import Parameter
    g, sample, status, deadline = _robust_loop(graph)
    sample(0)
    # 200 sets of mu, one per sample, far faster than a margin is found: each set answered
    # at once by the node's check, each sample by the gains in force
    values = [0.55 + 0.3 * ((7 * i) % 200) / 200 for i in range(199)] + [0.85]
    for k, mu in enumerate(values, start=1):
        res = g.node.set_parameters([Parameter('mu', value=mu)])[0]
        assert res.successful, res.reason
        sample(k)
    k = len(values) + 1
    end = time.monotonic() + 120
    while not (status and json.loads(status[-1].data)['mu'] == 0.85) and \
            time.monotonic() < end:
        sample(k)
        k += 1
    # the newest set took over (the margins of the superseded ones never computed), with
    # its own deadline: mu 0.85 tolerates 4 samples (the test above)
    assert json.loads(status[-1].data)['mu'] == 0.85
    assert g.spin_until(lambda: deadline[-1].data == 4)
    assert all(json.loads(s.data)['mu'] in values for s in status)


def test_physical_and_start_parameters_are_read_only_and_a_refusal_says_so(graph):
    from rclpy.parameter import Parameter
    from flexarm_ros.nodes.plant_sim import PlantSim
    g = graph(PlantSim)
    for name, value in (('sample_time', 0.001), ('mode', 'realtime'), ('seed', 3)):
        before = g.node.get_parameter(name).value
        res = g.node.set_parameters([Parameter(name, value=value)])[0]
        assert not res.successful and 'read-only' in res.reason, (name, res.reason)
        assert g.node.get_parameter(name).value == before
    # a live one is taken
    assert g.node.set_parameters([Parameter('watchdog_timeout', value=0.2)])[0].successful


class _Rig:
    """The test as the rig: a TCP server speaking the frame protocol to the bridge."""

    def __init__(self):
        import socket
        self.srv = socket.socket()
        self.srv.bind(('127.0.0.1', 0))
        self.srv.listen(1)
        self.port = f'tcp://127.0.0.1:{self.srv.getsockname()[1]}'
        self.conn = None

    def accept(self):
        self.srv.settimeout(20)
        self.conn, _ = self.srv.accept()
        self.conn.setblocking(False)

    def send(self, data):
        self.conn.sendall(data)

    def received(self, decoder):
        out = []
        while True:
            try:
                chunk = self.conn.recv(65536)
            except BlockingIOError:
                return out
            if not chunk:
                return out
            out += decoder.feed(chunk)

    def close(self):
        for s in (self.conn, self.srv):
            if s is not None:
                s.close()


def test_the_bridge_sends_0_v_on_its_own_watchdog_and_counts_link_errors(graph):
    import threading
    from diagnostic_msgs.msg import DiagnosticArray
    from flexarm_core.rig import Command, encode_sample, FrameDecoder, Sample
    from flexarm_ros.nodes.hardware_bridge import HardwareBridge
    rig = _Rig()
    t = threading.Thread(target=rig.accept, daemon=True)
    t.start()
    try:
        g = graph(HardwareBridge, port=rig.port, watchdog_timeout=0.05)
        t.join(20)
        assert rig.conn is not None
        diags = g.collect(DiagnosticArray, '/diagnostics', 10)
        dec = FrameDecoder()
        # no controller: samples come in, and after 0.05 s without a command the bridge
        # answers with 0 V itself
        frames = []
        for k in range(60):                           # 60 samples, ~0.3 s
            rig.send(encode_sample(Sample(k, 1000, 0)))
            g.spin_until(lambda: False, 0.005)
            frames += rig.received(dec)
        g.spin_until(lambda: False, 0.2)
        frames += rig.received(dec)
        commands = [f for f in frames if isinstance(f, Command)]
        assert commands and all(c.volts == 0.0 for c in commands)
        # link errors: 7 bytes of garbage and one frame with a broken CRC, then good frames
        bad = bytearray(encode_sample(Sample(60, 1000, 0)))
        bad[-1] ^= 0xFF
        rig.send(b'\x00garbag' + bytes(bad) + encode_sample(Sample(61, 1000, 0)))

        def link_values():
            for arr in diags:
                for st in arr.status:
                    if st.name == 'hardware_bridge: rig link':
                        v = {kv.key: kv.value for kv in st.values}
                        if int(v.get('crc_errors', 0)) >= 1:
                            return v
            return None
        assert g.spin_until(lambda: link_values() is not None, 10)
        v = link_values()
        assert int(v['crc_errors']) == 1
        assert int(v['dropped_bytes']) >= 7                 # the garbage, and the bad sync
        assert int(v['watchdog']) >= 1
        assert int(v['samples']) >= 61
    finally:
        rig.close()


class _RampEstimator:
    """The payload estimator node fed an open-loop ramp (Table 5.1's experiment).

    The single-mass carbon arm, 60.82 g, ramped by the motor PD; the probe publishes its
    measured ``joint_states`` and ``coupling_torque`` sample by sample.
    """

    def __init__(self, graph, *extra_pubs):
        from rclpy.qos import DurabilityPolicy
        from flexarm_core.scenario import scenario_from_dict
        from flexarm_ros.nodes.payload_estimator import PayloadEstimatorNode
        sc = scenario_from_dict(dict(
            platform='carbon_fibre', km='thesis', payload=0.06082,
            model={'type': 'single_mass'}, sample_time=0.002, duration=0.6,
            reference=dict(type='ramp', target=5.0, slope=1.0),
            controller=dict(type='motor_pd', a=0.02, compensate_coupling=True),
            sensors={'encoder': False}))
        self.res, _ = sc.run()
        self.g = g = graph(PayloadEstimatorNode, wf=10.0, rule='relative', window=100,
                           rel_tol=0.15)
        self.stds = g.collect(Float64, 'payload/std')
        self.latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                                  durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.payload = g.collect(Float64, 'payload', self.latched)
        self.js = g.probe.create_publisher(JointState, 'joint_states', REL)
        self.gc = g.probe.create_publisher(WrenchStamped, 'coupling_torque', REL)
        self.extra = [g.probe.create_publisher(t, name, self.latched) for t, name in extra_pubs]
        assert g.spin_until(lambda: self.js.get_subscription_count()
                            and self.gc.get_subscription_count()
                            and all(p.get_subscription_count() for p in self.extra)
                            and g.node.pub_std.get_subscription_count())

    def send(self, samples=None):
        """Publish the record's ``samples`` (default all), each answered by a std."""
        res, n0 = self.res, len(self.stds)
        ks = range(len(res.t)) if samples is None else samples
        for i, k in enumerate(ks):
            m = JointState(name=['motor'], position=[float(res.measured_theta_m[0, k])])
            m.header.stamp.sec, m.header.stamp.nanosec = divmod(k * 2_000_000, 1_000_000_000)
            self.js.publish(m)
            self.gc.publish(_torque(k, float(res.measured_g_coup[0, k])))
            self.g.spin_until(lambda: len(self.stds) > n0 + i, 5)
        return len(ks)


def test_the_payload_estimator_publishes_the_window_std_and_accepts_by_its_rule(graph):
    r = _RampEstimator(graph)
    r.send()
    assert r.g.spin_until(lambda: bool(r.payload), 5)
    # the relative rule: accepted when the window's std falls below 15 % of its mean, so
    # the std published with the accepting sample is below 0.15 x the estimate
    est = r.payload[0].data
    assert est == pytest.approx(0.06082, rel=0.015)     # Table 5.1: within a few %
    finite = [s.data for s in r.stds if s.data >= 0]
    assert finite and min(finite) < 0.15 * est
    assert len(r.stds) == len(r.res.t)                  # one std per joined sample


@pytest.mark.parametrize('missing', [5, 40])
def test_samples_the_payload_estimator_never_read_are_bridged_or_withhold_its_estimate(
        graph, missing):
    # the ramp with samples 60 .. 60 + missing - 1 never delivered (a node that fell behind
    # its keep-last input): 5 missing are bridged from the stamps and the estimate is the
    # complete record's (Table 5.1: within a few %); 40 (over the 30 bridged with the
    # estimates kept) withhold the estimates for 466 samples after the gap, longer than
    # this record: no payload rather than one from the interpolated span
    r = _RampEstimator(graph)
    sent = r.send([k for k in range(len(r.res.t)) if not 60 <= k < 60 + missing])
    assert len(r.stds) == sent                          # every sample delivered was joined
    assert r.g.node.est.bridged == missing
    if missing <= 30:
        assert r.g.spin_until(lambda: bool(r.payload), 5)
        assert r.payload[0].data == pytest.approx(0.06082, rel=0.015)
    else:
        r.g.spin_until(lambda: bool(r.payload), 1.0)
        assert not r.payload and r.g.node.est.long_gaps == 1


def test_a_new_plant_run_starts_a_new_payload_estimation(graph):
    import json
    from flexarm_ros.common import RUN_EVENTS
    # the ramp run twice: the plant announces each run on run_events and its clock and arm
    # start over.  The second run is estimated as the first was (the same record: the same
    # estimate); run on across the jump, the filter took the arm's jump back to 0 for an
    # acceleration and the ramp's estimate never came
    r = _RampEstimator(graph, (String, RUN_EVENTS))
    events = r.extra[0]
    for n, run in enumerate(('first', 'second'), start=1):
        ev = {'run': run, 'event': 'start', 'sample': 0, 'time': 0.0, 'position': 0.0}
        events.publish(String(data=json.dumps(ev)))
        assert r.g.spin_until(lambda: r.g.node.events.seen is not None
                              and r.g.node.events.seen['run'] == run)
        r.send()
        assert r.g.spin_until(lambda: len(r.payload) >= n, 5), run
    assert r.payload[0].data == pytest.approx(0.06082, rel=0.015)     # Table 5.1
    assert r.payload[1].data == pytest.approx(r.payload[0].data, rel=1e-12)


def _torque(k, value):
    w = WrenchStamped()
    w.header.stamp.sec, w.header.stamp.nanosec = divmod(k * 2_000_000, 1_000_000_000)
    w.wrench.torque.z = value
    return w


@pytest.mark.parametrize('compression', ['none', 'zstd'])
def test_the_recorder_writes_mcap_chunks_compressed_as_asked(graph, tmp_path, compression):
    import json
    from rosbags.rosbag2 import Reader
    from flexarm_ros.common import LATCHED
    from flexarm_ros.nodes.recorder import Recorder
    bag = tmp_path / 'bag'
    g = graph(Recorder, bag_path=str(bag), compression=compression, topics=['joint_states'])
    status = g.collect(String, 'recorder/status', LATCHED)
    js = g.probe.create_publisher(JointState, 'joint_states', REL)
    assert g.spin_until(lambda: js.get_subscription_count() >= 1)
    for k in range(50):
        m = JointState(name=['motor'], position=[0.001 * k])
        m.header.stamp.sec, m.header.stamp.nanosec = divmod(k * 2_000_000, 1_000_000_000)
        js.publish(m)
    assert g.spin_until(lambda: status and
                        json.loads(status[-1].data).get('/flexarm/joint_states') == 50)
    g.node.close()                                     # what Ctrl-C does: the bag closed
    with Reader(bag) as reader:
        assert sum(c.msgcount for c in reader.connections) == 50
    data = b''.join(f.read_bytes() for f in bag.glob('*.mcap'))
    assert (b'zstd' in data) == (compression == 'zstd')


def test_identify_runs_the_experiment_from_where_the_arm_holds_and_refuses_otherwise(graph):
    from rosgraph_msgs.msg import Clock
    from std_srvs.srv import Trigger
    from flexarm_ros.nodes.trajectory_server import TrajectoryServer
    ident = str(ROOT / 'config' / 'scenarios' / 'identify_carbon.yaml')
    g = graph(TrajectoryServer, scenario=ident)
    clock = g.probe.create_publisher(Clock, '/clock', REL)
    refs = g.collect(JointState, 'reference')
    answers = _Texts(g.collect(String, 'reference/status', 10))
    k = 5000                                          # 10 s into the run: the arm holds 0.3
    _announce(g, 'start', k, 0.3)
    assert _tick(g, clock, refs, k).position[0] == 0.3
    reply = g.call(Trigger, 'trajectory_server/identify', Trigger.Request())
    assert reply.success and reply.message.startswith('accepted: identification experiment'), \
        reply.message
    # the first move starts reference.t0 = 0.5 s after the call, from 0.3 rad, and every
    # level stays within reference.amplitude = 0.08 rad of it
    assert _tick(g, clock, refs, k + 250).position[0] == 0.3
    assert _tick(g, clock, refs, k + 251).position[0] != 0.3
    # during the experiment: a goal and a second experiment are refused, saying why
    goal = g.probe.create_publisher(Float64, 'goal', 10)
    assert g.spin_until(lambda: goal.get_subscription_count() >= 1)
    n = len(answers)
    goal.publish(Float64(data=1.0))
    assert g.spin_until(lambda: len(answers) > n)
    assert answers[-1].startswith('refused: the identification experiment runs until')
    again = g.call(Trigger, 'trajectory_server/identify', Trigger.Request())
    assert not again.success and 'moving' in again.message
    # (the ticks in time order: the server refuses a /clock that goes back)
    seen = [_tick(g, clock, refs, j).position[0] for j in range(k + 251, k + 11400, 97)]
    assert max(abs(p - 0.3) for p in seen) <= 0.08 + 1e-12
    assert max(abs(p - 0.3) for p in seen) >= 0.04
    # 12 moves and their rests: 22.2 s after the first move the arm holds 0.3 again
    assert _tick(g, clock, refs, k + 250 + 11200).position[0] == pytest.approx(0.3, abs=1e-12)


def test_identify_is_refused_when_the_scenario_has_no_experiment(graph):
    from std_srvs.srv import Trigger
    from flexarm_ros.nodes.trajectory_server import TrajectoryServer
    g = graph(TrajectoryServer, play_scenario=True)        # robust_carbon: a polynomial move
    reply = g.call(Trigger, 'trajectory_server/identify', Trigger.Request())
    assert not reply.success
    assert "reference is 'polynomial', not an identification experiment" in reply.message


def test_a_node_freezes_its_startup_heap_so_a_full_collection_in_the_loop_scans_only_new_objects(
        monkeypatch):
    import gc
    from flexarm_ros.common import freeze_startup_heap
    try:
        tracked = len(gc.get_objects())             # rclpy, numpy, scipy, the core...
        frozen = freeze_startup_heap()
        assert frozen == gc.get_freeze_count() >= 0.9 * tracked
        # what the loop makes later is still collected: a cycle made after the freeze goes
        import weakref

        class Cyclic:
            pass
        made = Cyclic()
        made.me = made                               # refcounting alone never frees it
        ref = weakref.ref(made)
        del made
        assert ref() is not None
        gc.collect()
        assert ref() is None and gc.get_freeze_count() == frozen
        gc.unfreeze()
        monkeypatch.setenv('FLEXARM_GC_FREEZE', '0')
        assert freeze_startup_heap() == 0 and gc.get_freeze_count() == 0
    finally:
        gc.unfreeze()


def test_a_second_plant_is_refused_at_its_start_naming_the_first(graph):
    from flexarm_core.errors import FlexarmError
    from flexarm_ros.nodes.plant_sim import PlantSim
    g = graph(PlantSim)
    assert g.node.start_conditions() is not None     # alone on joint_states: no refusal
    first = g.probe.create_publisher(JointState, 'joint_states', REL)   # the plant running
    assert g.spin_until(lambda: g.node.count_publishers('/flexarm/joint_states') >= 2)
    with pytest.raises(FlexarmError, match=r'/flexarm/joint_states already has a publisher '
                       r'besides this plant \(.*/flexarm/probe.*\): one plant or bridge per '
                       'namespace, start refused'):
        g.node.start_conditions()
    first.destroy()


def test_two_command_publishers_are_refused_even_when_their_nodes_share_a_name(graph):
    from flexarm_ros.nodes.plant_sim import PlantSim
    g = graph(PlantSim)
    twins = [rclpy.create_node('robust_controller', namespace='/flexarm', context=g.ctx)
             for _ in range(2)]
    try:
        for node in twins:
            g.ex.add_node(node)
        a = twins[0].create_publisher(JointState, 'motor_command/stamped', REL)
        assert g.spin_until(lambda: g.node.sub_st.get_publisher_count() == 1)
        assert not g.node._pub_check.refused()
        twins[1].create_publisher(JointState, 'motor_command/stamped', REL)
        assert g.spin_until(lambda: g.node.sub_st.get_publisher_count() == 2)
        assert g.node._pub_check.refused()
        assert g.node.guard.fault == ('more than one motor_command publisher: '
                                      '/flexarm/robust_controller, /flexarm/robust_controller')
        twins[0].destroy_publisher(a)
        assert g.spin_until(lambda: g.node.sub_st.get_publisher_count() == 1)
        assert g.spin_until(lambda: not g.node._pub_check.refused(), 5)
    finally:
        for node in twins:
            g.ex.remove_node(node)
            node.destroy_node()


@pytest.mark.parametrize('given, refused', [({'max_command_age': 50}, True),
                                            ({'max_command_age': 7}, False), ({}, False)])
def test_a_start_value_of_max_command_age_above_the_controllers_deadline_ends_the_start(
        graph, given, refused):
    from std_msgs.msg import Int32
    from flexarm_core.errors import FlexarmError
    from flexarm_ros.common import LATCHED
    from flexarm_ros.nodes.plant_sim import PlantSim
    g = graph(PlantSim, **given)
    pub = g.probe.create_publisher(Int32, 'motor_command/deadline', LATCHED)
    pub.publish(Int32(data=2 if not given else 7))        # the controller's tolerated delay
    assert g.spin_until(lambda: g.node.deadline.tolerated is not None)
    if refused:
        with pytest.raises(FlexarmError, match=r'^max_command_age 50 samples is above the 7 '
                           "samples of command delay the controller's loop tolerates"):
            g.node.start_conditions()
        return
    g.node.start_conditions()
    # the default (3) is lowered to what the loop tolerates; a given value within it is kept
    assert g.node.deadline.limit == (7 if given else 2)


def test_the_plant_keeps_no_samples_without_a_record_and_a_bounded_one_with(graph, tmp_path):
    from flexarm_ros.nodes.plant_sim import PlantSim
    g = graph(PlantSim, mode='realtime')
    for _ in range(2000):                              # samples of a run without record_path
        g.node.publish_sample()
        g.node.advance(0.0)
    assert len(g.node.log) <= 1 and len(g.node._arrivals) == 0
    rec = tmp_path / 'run.npz'
    h = graph(PlantSim, mode='realtime', record_path=str(rec), record_samples=500)
    for _ in range(2000):
        h.node.publish_sample()
        h.node.advance(0.0)
    h.node.close()
    data = np.load(rec)
    assert len(data['t']) == 500 and int(data['record_dropped']) == 1500
    np.testing.assert_allclose(data['t'], np.arange(1500, 2000) * 0.002, rtol=0, atol=1e-12)


@pytest.mark.parametrize('theta_m, g', [(0.0, 0.0), (0.4, 0.05), (-1.2, -0.3), (2.5, 0.6)])
def test_the_beam_markers_end_at_the_tip_the_gauge_implies(graph, theta_m, g):
    from visualization_msgs.msg import MarkerArray
    from flexarm_core.beam import joint_positions
    from flexarm_core.platforms import load_platform
    from flexarm_ros.nodes.beam_visualizer import BeamVisualizer
    v = graph(BeamVisualizer)
    markers = v.collect(MarkerArray, 'beam/markers')
    joints = v.collect(JointState, 'beam/joint_states')
    js = v.probe.create_publisher(JointState, 'joint_states', REL)
    torque = v.probe.create_publisher(WrenchStamped, 'coupling_torque', REL)
    assert v.spin_until(lambda: js.get_subscription_count() and torque.get_subscription_count())
    js.publish(_joint_states(7, theta_m))
    w = _raw(7, g)                                    # the torque at the root, N m
    torque.publish(w)
    assert v.spin_until(lambda: markers and joints)
    arm = load_platform('carbon_fibre')
    # the tip angle the gauge implies (2.68): the deflection is G / c, the tip lagging the
    # hub for a positive coupling torque
    theta_t = theta_m - g / arm.link.stiffness
    beam = next(m for m in markers[-1].markers if m.ns == 'beam')
    tip = beam.points[-1]
    assert beam.header.frame_id == 'flexarm_base' and beam.header.stamp == w.header.stamp
    assert (beam.points[0].x, beam.points[0].y) == (0.0, 0.0)
    r = math.hypot(tip.x, tip.y)
    e = theta_t - theta_m
    np.testing.assert_allclose([tip.x, tip.y], [r * math.cos(theta_t), r * math.sin(theta_t)],
                               rtol=0, atol=1e-6)
    assert arm.link.length * math.cos(e) - 1e-9 <= r <= arm.link.length + 1e-9
    payload = next(m for m in markers[-1].markers if m.ns == 'payload')
    np.testing.assert_allclose([payload.pose.position.x, payload.pose.position.y],
                               [tip.x, tip.y], atol=1e-12)
    np.testing.assert_allclose(joints[-1].position, joint_positions(theta_m, theta_t),
                               atol=1e-12)


def test_a_lasting_warning_is_published_once_a_second_not_at_every_sample(graph):
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    from flexarm_ros.nodes.plant_sim import PlantSim, SATURATION_STREAK
    g = graph(PlantSim, mode='realtime')
    diags = g.collect(DiagnosticArray, '/diagnostics')
    assert g.spin_until(lambda: g.node.diag.pub.get_subscription_count() >= 1)
    g.node.diagnose(force=True)
    assert g.spin_until(lambda: diags)
    start, n0 = time.monotonic(), len(diags)
    k = 0
    while time.monotonic() - start < 0.5:           # 250 samples' worth, the streak growing
        k += 1
        g.node._saturated_for = SATURATION_STREAK + k * 0.002
        g.node.diagnose()
        g.ex.spin_once(timeout_sec=0.002)
    g.spin_until(lambda: False, 0.2)
    warns = [s for m in diags[n0:] for s in m.status if s.level == DiagnosticStatus.WARN]
    assert k > 50 and 1 <= len(warns) <= 2, (k, len(warns))
    assert warns[0].message == f'command saturated over {SATURATION_STREAK:g} s'
    values = {v.key: v.value for v in warns[-1].values}
    assert float(values['saturated for (s)']) > SATURATION_STREAK


def test_the_beam_visualizer_survives_bad_input_and_draws_only_finite_beams(graph):
    from visualization_msgs.msg import MarkerArray
    from flexarm_ros.nodes.beam_visualizer import BeamVisualizer
    v = graph(BeamVisualizer, rate=500.0)             # a frame per sample
    markers = v.collect(MarkerArray, 'beam/markers')
    js = v.probe.create_publisher(JointState, 'joint_states', REL)
    torque = v.probe.create_publisher(WrenchStamped, 'coupling_torque', REL)
    ref = v.probe.create_publisher(JointState, 'reference', REL)
    assert v.spin_until(lambda: js.get_subscription_count() and torque.get_subscription_count()
                        and ref.get_subscription_count())
    bad_js = [JointState(name=['motor'], position=[math.nan]), JointState(name=['tip']),
              JointState(name=['motor', 'motor'], position=[0.1, 0.2]),
              JointState(name=['motor'], position=[]), JointState(name=['motor'],
                                                                  position=[1e300])]
    k = 0
    for msg in bad_js + [_joint_states(0, 0.2)]:        # bad ones, then a good one
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(k * 2_000_000, 10 ** 9)
        js.publish(msg)
        torque.publish(_raw(k, 0.01))
        ref.publish(JointState(name=['tip'], position=[math.inf]))
        v.spin_until(lambda: False, 0.1)               # each read (keep-last readers)
        k += 1
    for g in (math.nan, math.inf, 1e9, 50.0):          # torques the beam cannot draw
        js.publish(_joint_states(k, 0.2))
        torque.publish(_raw(k, g))
        v.spin_until(lambda: False, 0.1)
        k += 1
    assert markers, 'nothing drawn from the good samples'
    for m in markers:
        for marker in m.markers:
            pts = [(p.x, p.y) for p in marker.points] + [(marker.pose.position.x,
                                                          marker.pose.position.y)]
            assert all(math.isfinite(x) and math.isfinite(y) for x, y in pts)
    assert v.node.inputs_bad.counts                    # every bad one counted
