"""Realtime across processes: what the graph promises, judged by the plant's own record.

Every node its own process over DDS on the module's domain, as ``ros2 launch`` starts them.
The promises (issue #23): a stamped command is applied only while it answers a sample at
most ``max_command_age`` samples old (else 0 V, counted per cause); no motion without a
goal, also under load, after a stall of the controller, under a flood of hand-made
messages and after a ``~/reset``; a goal whose client gave up never starts.  Timing is not
judged (a loaded machine is slow); only what the rule promises whatever the timing.
"""

from pathlib import Path
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')

from flexarm_ros.graph.processes import busy_loops, popen, start_node, stop_all  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = str(ROOT / 'config' / 'scenarios' / 'adaptive_carbon.yaml')
LAUNCH = str(ROOT / 'launch' / 'sim.launch.yaml')


@pytest.fixture()
def procs():
    running = []
    yield running
    stop_all(running, timeout=20)


@pytest.fixture()
def busy():
    """A busy loop on each core for the test's duration (ended by the test)."""
    with busy_loops(2) as loops:
        yield loops


def _rest_bound(age, at=0.0):
    """How far the loop moves the arm at rest under the commands a run applied (rad).

    The closed loop offline (``flexarm simulate`` of the same scenario and seed, holding
    ``at``), its plant applying at each sample the command of the age the realtime plant
    recorded (``age``: -1 = 0 V; :func:`flexarm_core.simulation.simulate`'s
    ``command_age``): what the gauge noise (Table 5.7: variance 1e-5 N^2 m^2) moves the arm
    by under that run's own delays and 0 V gaps, whatever the machine's load made them.  The
    largest motor or tip excursion from ``at`` over 16 noise draws (the realtime one is
    another draw: from the plant's start, not from ``at``'s), times 1.5 (the realtime
    controller may have read fewer samples than the offline one: bridged,
    flexarm_core.control.gaps).  A command the replayed loop would not compute (a kick
    after a gap, a stale one) shows as more.
    """
    from flexarm_core.scenario import load_scenario
    age = np.asarray(age).astype(int)
    sc = load_scenario(SCENARIO, [f'reference={{type: step, start: {at!r}, target: {at!r}}}',
                                  f'duration={(len(age) - 1) * 0.002!r}', 'batch=16'])
    res, _ = sc.run(command_age=age)
    return 1.5 * max(float(np.max(np.abs(res.theta_t - at))),
                     float(np.max(np.abs(res.theta_m - at))))


def _counts(rec):
    return {k[len('commands_'):]: int(rec[k]) for k in rec.files if k.startswith('commands_')}


def _check_the_age_rule(rec):
    """Every applied command within the age limit; every sample counted once by cause."""
    age, cmd = rec['age'], rec['command']
    limit = int(rec['max_command_age'])
    assert age.max() <= limit, f'a command {age.max()} samples old was applied (limit {limit})'
    assert np.all(cmd[age < 0] == 0.0)                 # no command in force: 0 V
    counts = _counts(rec)
    assert sum(counts.values()) == len(age), counts    # honest: one cause per sample
    assert counts['fresh'] + counts['late'] == int(np.count_nonzero(age >= 0))
    return counts


def _start_graph(env, procs, *plant_params, controller='adaptive_controller', extra=()):
    sc = f'scenario:={SCENARIO}'
    for node in ('strain_torque_estimator', 'payload_estimator', 'trajectory_server'):
        procs.append(start_node(env, node, [sc, 'realtime_priority:=40', *extra]))
    ctrl = start_node(env, controller, [sc, 'realtime_priority:=40'])
    procs.append(ctrl)
    plant = start_node(env, 'plant_sim', [sc, 'mode:=realtime', 'wait_for_subscribers:=2',
                                          'realtime_priority:=40', *plant_params])
    procs.append(plant)
    return ctrl, plant


def test_at_rest_under_load_for_60_s_the_launched_graph_never_applies_a_stale_command(
        env, tmp_path, busy):
    out = tmp_path / 'rest.npz'
    launcher = popen([sys.executable, '-m', 'flexarm_ros.cli', 'launch', LAUNCH,
                      'controller:=adaptive', f'scenario:={SCENARIO}', 'mode:=realtime',
                      'duration:=60.0', f'record_path:={out}'], env, 'launch')
    try:
        launcher.wait(180)
    finally:
        if launcher.poll() is None:
            launcher.send_signal(signal.SIGINT)
            launcher.wait(30)
    _at_rest_by_its_promises(np.load(out), 30001, 'busy loop per core, 60 s at rest')


def _at_rest_by_its_promises(rec, samples, what):
    """A realtime run at rest judged by what realtime promises, whatever the load did."""
    assert len(rec['t']) == samples                    # every sample of the run at 2 ms
    counts = _check_the_age_rule(rec)
    # no goal: the arm stays at rest, within what the gauge noise moves the loop under the
    # delays and 0 V gaps this run had (the offline loop replayed with them)
    bound = _rest_bound(rec['age'])
    print(f'{what}: {counts}, overruns {int(rec["overruns"])}; '
          f'excursion {np.max(np.abs(rec["theta_m"])):.3g} (motor), '
          f'{np.max(np.abs(rec["theta_t"])):.3g} (tip), bound {bound:.3g} rad')
    assert bound < 1e-2
    assert np.max(np.abs(rec['theta_m'])) < bound
    assert np.max(np.abs(rec['theta_t'])) < bound
    assert int(rec['divergence_trips']) == 0


def test_the_container_launch_holds_the_realtime_contract_at_rest_under_load(env, tmp_path,
                                                                             busy):
    # the loop's nodes in one process (sim_container.launch.yaml), a busy loop per core:
    # the same promises as across processes, the nodes still each a named node
    out = tmp_path / 'container.npz'
    launch = str(ROOT / 'launch' / 'sim_container.launch.yaml')
    launcher = popen([sys.executable, '-m', 'flexarm_ros.cli', 'launch', launch,
                      'controller:=adaptive', f'scenario:={SCENARIO}', 'mode:=realtime',
                      'duration:=20.0', f'record_path:={out}'], env, 'launch')
    try:
        names = subprocess.run([sys.executable, '-m', 'flexarm_ros.cli', 'node', 'list'],
                               env=env, capture_output=True, text=True, timeout=120).stdout
        launcher.wait(180)
    finally:
        if launcher.poll() is None:
            launcher.send_signal(signal.SIGINT)
            launcher.wait(30)
    for node in ('container', 'plant_sim', 'adaptive_controller', 'trajectory_server',
                 'strain_torque_estimator', 'payload_estimator', 'beam_visualizer'):
        assert f'/flexarm/{node}\n' in names, names
    _at_rest_by_its_promises(np.load(out), 10001, 'container, busy loop per core, 20 s at rest')


def test_a_controller_stopped_for_100_ms_gets_0_v_within_the_age_limit_and_resumes(
        env, probe, procs, tmp_path):
    from std_msgs.msg import Float64
    out = tmp_path / 'stop.npz'
    applied = probe.collect(Float64, 'motor_command/applied')
    ctrl, plant = _start_graph(env, procs, f'record_path:={out}', 'duration:=0.0',
                               extra=['play_scenario:=true'])
    # the manoeuvre runs (0.5 s of samples driven) ...
    assert probe.spin_until(lambda: sum(v != 0.0 for v in applied) >= 250, 90, [plant])
    ctrl.send_signal(signal.SIGSTOP)                   # ... the controller stalls 100 ms
    time.sleep(0.1)
    ctrl.send_signal(signal.SIGCONT)
    n0 = len(applied)
    assert probe.spin_until(lambda: len(applied) >= n0 + 1000, 60, [plant])
    plant.send_signal(signal.SIGINT)
    plant.wait(30)
    rec = np.load(out)
    counts = _check_the_age_rule(rec)
    limit = int(rec['max_command_age'])
    # the stall left samples without a fresh command: held at most `limit` samples, then
    # 0 V (at least the 50 samples of the stall less the hold)
    assert counts['stale'] + counts['missing'] >= 50 - limit - 5, counts
    print(f'controller stopped 100 ms: {counts}, limit {limit}, oldest applied '
          f'{int(rec["age"].max())}')
    # ... and control resumed: commands applied again in each quarter of the last 1000
    # samples (how many depends on the machine's load: a loaded one blanks more, each
    # counted; 57 % applied without SCHED_FIFO beside a busy loop per core)
    tail = rec['age'][-1000:].reshape(4, 250) >= 0
    print(f'applied after the stall: {100 * tail.mean():.3g} % of the last 1000 samples')
    assert np.all(tail.any(axis=1))


def test_a_zero_stamped_flood_on_every_input_moves_nothing_and_is_counted(
        env, probe, procs, tmp_path):
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import WrenchStamped
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64
    diags = probe.collect(DiagnosticArray, '/diagnostics', field=None)
    truth = probe.collect(JointState, 'ground_truth/joint_states', field='position')
    applied = probe.collect(Float64, 'motor_command/applied')
    out = tmp_path / 'flood.npz'
    _ctrl, plant = _start_graph(env, procs, 'duration:=0.0', f'record_path:={out}')
    assert probe.spin_until(lambda: len(truth) >= 500, 90, [plant])
    pubs = {
        'joint_states': (probe.node.create_publisher(JointState, 'joint_states', 10),
                         JointState(name=['motor'], position=[0.5])),
        'strain_gauge/raw': (probe.node.create_publisher(WrenchStamped, 'strain_gauge/raw', 10),
                             None),
        'coupling_torque': (probe.node.create_publisher(WrenchStamped, 'coupling_torque', 10),
                            None),
        'reference': (probe.node.create_publisher(JointState, 'reference', 10),
                      JointState(name=['tip'], position=[1.0], velocity=[0.0], effort=[0.0])),
        '/clock': (probe.node.create_publisher(Clock, '/clock', 10), Clock()),
    }
    w = WrenchStamped()
    w.wrench.torque.z = 1.0
    pubs['strain_gauge/raw'] = (pubs['strain_gauge/raw'][0], w)
    pubs['coupling_torque'] = (pubs['coupling_torque'][0], w)
    assert probe.spin_until(lambda: all(p.get_subscription_count() >= 1
                                        for p, _ in pubs.values()), 30)
    start = len(truth)
    sent = 0
    t_end = time.monotonic() + 2.0
    nxt = time.monotonic()
    while time.monotonic() < t_end:                    # 1 kHz of each, stamp 0
        for pub, msg in pubs.values():
            pub.publish(msg)
        sent += 1
        nxt += 1e-3
        if sent % 20 == 0:
            rclpy.spin_once(probe.node, timeout_sec=0.0)   # take what arrived meanwhile
        time.sleep(max(0.0, nxt - time.monotonic()))
    probe.spin_for(3.0)                                # the 1 Hz reports with the counts
    plant.send_signal(signal.SIGINT)
    plant.wait(30)
    rec = np.load(out)
    _check_the_age_rule(rec)
    # the arm did not move: motor and tip within what the gauge noise alone moves the
    # ideal loop at rest (the flood's 0.5 rad, 1.0 rad and 1 V would show as far more)
    pos = np.stack([rec['theta_m'], rec['theta_t']], axis=1)
    bound = _rest_bound(rec['age'])
    print(f'excursion {np.max(np.abs(pos)):.3g} rad (bound {bound:.3g}), {_counts(rec)}, '
          f'overruns {int(rec["overruns"])}')
    assert bound < 1e-2
    assert np.max(np.abs(pos)) < bound
    assert all(abs(v) < 0.5 for v in applied[start:])
    # every flood message a node read was refused and counted, none twice (a node reads
    # the newest 3 of a topic: how many of the flood it took before the next ones
    # superseded them depends on the load, 20-100 %)
    values = {}
    for arr in diags:
        for st in arr.status:
            values[st.name] = {kv.key: kv.value for kv in st.values}
    refused = 'stamp older than the newest sample (refused)'
    ctrl = values['adaptive_controller: inputs']
    for topic in ('joint_states', 'coupling_torque', 'reference'):
        n = int(ctrl.get(f'{topic}: {refused}', 0))
        assert 1 <= n <= sent, (topic, n, sent)
    n = int(values['strain_torque_estimator: inputs'].get(f'strain_gauge/raw: {refused}', 0))
    assert 1 <= n <= sent, n
    n = int(values['trajectory_server: reference']['clock refused'])
    assert 1 <= n <= sent, n
    by_topic = [int(ctrl.get(f'{t}: {refused}', 0))
                for t in ('joint_states', 'coupling_torque', 'reference')]
    print(f'flood: {sent} of each sent; refused by the controller {by_topic}, /clock {n}; '
          f'largest excursion {np.max(np.abs(pos)):.3g} rad')


def test_after_a_trip_and_reset_without_a_goal_the_arm_stays_where_it_is(
        env, probe, procs, tmp_path):
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter
    from std_msgs.msg import Float64
    from std_srvs.srv import Trigger
    from sensor_msgs.msg import JointState
    out = tmp_path / 'reset.npz'
    applied = probe.collect(Float64, 'motor_command/applied')
    speed = probe.collect(JointState, 'ground_truth/joint_states', field='velocity')
    _ctrl, plant = _start_graph(env, procs, f'record_path:={out}', 'duration:=0.0')
    assert probe.spin_until(lambda: len(applied) >= 500, 90, [plant])
    goal = probe.node.create_publisher(Float64, 'goal', 10)
    assert probe.spin_until(lambda: goal.get_subscription_count() >= 1, 30)
    goal.publish(Float64(data=0.5))
    # mid-move, the motor-angle limit is lowered under the arm: a trip (0 V, latched)
    params = probe.node.create_client(SetParameters, 'plant_sim/set_parameters')
    assert params.wait_for_service(30)
    assert probe.spin_until(lambda: sum(v != 0.0 for v in applied) >= 300, 60, [plant])
    fut = params.call_async(SetParameters.Request(parameters=[
        Parameter('limit_motor_angle', value=0.05).to_parameter_msg()]))
    assert probe.spin_until(fut.done, 30)
    # the arm comes to rest at 0 V (the beam's swing dies out through the motor's friction)
    assert probe.spin_until(lambda: len(speed) > 500 and
                            max(max(abs(v) for v in w) for w in speed[-250:]) < 1e-3, 60,
                            [plant])
    fut = params.call_async(SetParameters.Request(parameters=[
        Parameter('limit_motor_angle', value=6.28).to_parameter_msg()]))
    assert probe.spin_until(fut.done, 30)
    reset = probe.node.create_client(Trigger, 'plant_sim/reset')
    assert reset.wait_for_service(30)
    n_reset = len(applied)
    fut = reset.call_async(Trigger.Request())
    assert probe.spin_until(fut.done, 30) and fut.result().message.startswith('cleared')
    # 1200 samples driven after the reset (a loaded machine blanks some, 0 V, counted)
    assert probe.spin_until(lambda: sum(v != 0.0 for v in applied[n_reset:]) >= 1200, 120,
                            [plant])
    plant.send_signal(signal.SIGINT)
    plant.wait(30)
    rec = np.load(out)
    _check_the_age_rule(rec)
    # the latched trip: the longest run of exactly 0 V (seconds: the arm came to rest in it;
    # the age rule's 0 V gaps last a few samples), begun past the lowered limit; the reset
    # ends it
    zero = np.concatenate([[0], (rec['command'] == 0.0).astype(np.int8), [0]])
    starts, ends = np.nonzero(np.diff(zero) == 1)[0], np.nonzero(np.diff(zero) == -1)[0]
    longest = int(np.argmax(ends - starts))
    k_trip, k_reset = int(starts[longest]), int(ends[longest])
    assert k_reset - k_trip > 250 and int(rec['divergence_trips']) >= 1
    after = rec['theta_m'][k_reset:]
    assert len(after) > 1000
    # no motion: the hold is where the arm was (the noise's jitter aside; the old rule
    # drove it back to the position held before the trip, 0.05 rad or more away)
    bound = _rest_bound(rec['age'][k_reset:], at=float(after[0]))
    travel = np.max(np.abs(after - after[0]))
    print(f'reset at {after[0]:.4g} rad (trip at 0.05): travel after it {travel:.3g} rad, '
          f'bound {bound:.3g}')
    assert bound < 1e-2
    assert travel < bound


def test_a_goal_whose_deadline_passes_before_its_start_never_starts(env, probe, procs):
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String
    status = probe.collect(String, 'reference/status')
    refs = probe.collect(JointState, 'reference', field='position')
    clock = probe.collect(Clock, '/clock', field='clock')
    _ctrl, plant = _start_graph(env, procs, 'duration:=0.0')
    assert probe.spin_until(lambda: len(refs) >= 500, 90, [plant])
    # `flexarm goal --timeout` sends its goal with the deadline; answered in time, it runs
    cmd = subprocess.run([sys.executable, '-m', 'flexarm_ros.cli', 'goal', '0.5',
                          '--timeout', '20'], env=env, capture_output=True, text=True,
                         timeout=60)
    assert cmd.returncode == 0 and 'accepted' in cmd.stdout, cmd.stderr
    probe.spin_for(3.0)
    n0, n_status = len(refs), len(status)
    # a goal that must start within 50 ms of ROS time (the max-accel design alone takes
    # 0.3 s or more): refused at its start sample, never executed
    goal = probe.node.create_publisher(JointState, 'goal/stamped', 10)
    assert probe.spin_until(lambda: goal.get_subscription_count() >= 1, 30)
    now = clock[-1].sec * 1_000_000_000 + clock[-1].nanosec + 50_000_000
    msg = JointState(name=['tip'], position=[-0.5])
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(now, 1_000_000_000)
    goal.publish(msg)
    assert probe.spin_until(lambda: len(status) > n_status, 30)
    assert status[-1].startswith('refused: deadline'), status[-1]
    probe.spin_for(3.0)
    held = [p[0] for p in refs[n0:]]
    assert max(held) - min(held) < 1e-9 and abs(held[-1] - 0.5) < 1e-9


@pytest.mark.parametrize('param, words', [
    ('payload:=-1.0', ['payload', '-1.0']),
    ('mode:=bogus', ['mode', 'lockstep, realtime', 'bogus']),
    ('max_command_age:=-3', ['max_command_age']),
    ('duration:=true', ['duration']),
])
def test_a_bad_start_value_is_refused_in_one_line_naming_the_parameter(env, param, words):
    cmd = [sys.executable, '-m', 'flexarm_ros.cli', 'run', 'plant_sim', '--ros-args',
           '-r', '__ns:=/flexarm', '-p', param]
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=60)
    assert done.returncode == 2, done.stderr
    err = [line for line in done.stderr.splitlines() if line.startswith('error:')]
    assert len(err) == 1 and 'Traceback' not in done.stderr, done.stderr
    for w in words:
        assert w in err[0], err[0]


def test_an_int_where_a_double_is_declared_is_taken_as_the_double_it_means(env, tmp_path):
    # `duration:=2` (what a launch argument gives) is 2.0 s, not a type error
    out = tmp_path / 'int.npz'
    procs = []
    try:
        sc = f'scenario:={SCENARIO}'
        for node in ('strain_torque_estimator', 'payload_estimator', 'trajectory_server',
                     'adaptive_controller'):
            procs.append(start_node(env, node, [sc, 'play_scenario:=true']))
        plant = start_node(env, 'plant_sim', [sc, 'duration:=1', f'record_path:={out}',
                                              'wait_for_subscribers:=2'])
        procs.append(plant)
        assert plant.wait(120) == 0
    finally:
        stop_all(procs, timeout=20)
    assert len(np.load(out)['t']) == 501


def test_max_command_age_above_the_controllers_tolerated_delay_is_refused_with_the_reason(
        env, probe, procs):
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter
    from std_msgs.msg import Int32
    from diagnostic_msgs.msg import DiagnosticArray
    from flexarm_ros.common import LATCHED
    deadline = probe.collect(Int32, 'motor_command/deadline', LATCHED)
    diags = probe.collect(DiagnosticArray, '/diagnostics', field=None)
    _ctrl, plant = _start_graph(env, procs, 'duration:=0.0')
    assert probe.spin_until(lambda: bool(deadline), 90, [plant])
    tolerated = deadline[-1]
    assert tolerated == 6                               # adaptive_carbon: `flexarm deadline`

    def known():
        """The deadline as the plant reports knowing it (it may arrive there later)."""
        for arr in reversed(diags):
            for st in arr.status:
                if st.name == 'plant_sim: motor command':
                    return {kv.key: kv.value for kv in st.values}.get('command delay tolerated')
        return None
    # before the plant knows the deadline it takes any max_command_age, and lowers the
    # limit when the deadline arrives (test_deadline's rule); once it knows, it refuses
    assert probe.spin_until(lambda: known() == str(tolerated), 60, [plant])
    client = probe.node.create_client(SetParameters, 'plant_sim/set_parameters')
    assert client.wait_for_service(30)

    def set_age(n):
        fut = client.call_async(SetParameters.Request(parameters=[
            Parameter('max_command_age', value=n).to_parameter_msg()]))
        assert probe.spin_until(fut.done, 30)
        return fut.result().results[0]
    too_old = set_age(tolerated + 1)
    assert not too_old.successful
    assert 'max_command_age 7' in too_old.reason and 'tolerates' in too_old.reason
    assert set_age(tolerated).successful
