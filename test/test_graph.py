"""The ROS 2 node graph: real rclpy processes over real DDS on a private domain."""

import os
from pathlib import Path
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')

from flexarm_core.scenario import load_scenario  # noqa: E402
from flexarm_ros.graph.domains import localhost_env  # noqa: E402
from flexarm_ros.graph.processes import start_node, stop_all  # noqa: E402
from rosprobe import nonzero_count, Probe  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = str(ROOT / 'config' / 'scenarios' / 'robust_carbon.yaml')


@pytest.fixture(scope='module')
def ros_env(ros_domain):
    env = localhost_env(ros_domain)
    env.setdefault('RCUTILS_LOGGING_BUFFERED_STREAM', '1')
    old = {k: os.environ.get(k) for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE')}
    os.environ.update({k: env[k] for k in old})
    yield env
    for k, v in old.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


def _shm_clean(env):
    """Remove the shared-memory files a SIGKILLed participant leaves (ROS-NOTES)."""
    tool = Path(sys.executable).parent / 'fastdds'
    if tool.exists():
        subprocess.run([str(tool), 'shm', 'clean'], env=env, capture_output=True, timeout=30)


class Graph:
    """Processes started by a test, all ended by it."""

    def __init__(self, env):
        self.env = env
        self.procs = []

    def start(self, node, *params, ns='/flexarm', params_file=None):
        proc = start_node(self.env, node, params, ns, params_file)
        self.procs.append(proc)
        return proc

    def stop(self):
        stop_all(self.procs, timeout=10)
        self.procs = []


@pytest.fixture()
def graph(ros_env, monkeypatch, request, tmp_path):
    """The test's processes, their output in the test's directory.

    A failed test's report ends with the tail of each log (conftest).
    """
    from flexarm_ros.graph import processes
    monkeypatch.setattr(processes, 'LOG_DIR', tmp_path / 'process-logs')
    request.node.process_logs = tmp_path / 'process-logs'
    g = Graph(ros_env)
    yield g
    g.stop()


@pytest.fixture()
def probe(ros_env):
    p = Probe()
    yield p
    p.close()


def _lockstep_run(graph, out, controller='robust_controller', scenario=SCENARIO,
                  extra=(), timeout=120, probe=None, subscribers=2):
    graph.start('strain_torque_estimator', f'scenario:={scenario}')
    graph.start('payload_estimator', f'scenario:={scenario}')
    graph.start('trajectory_server', f'scenario:={scenario}', 'play_scenario:=true')
    graph.start(controller, f'scenario:={scenario}')
    # joint_states: payload estimator and controller (the strain estimator subscribes it
    # only for a listener of its tip estimate)
    plant = graph.start('plant_sim', f'scenario:={scenario}', f'record_path:={out}',
                        f'wait_for_subscribers:={subscribers}', *extra)
    if probe is None:
        plant.wait(timeout)
    else:
        # the probe takes its messages while the nodes live: one that spun only after
        # graph.stop() was seen to miss the nodes' last seconds of /diagnostics (Fast DDS)
        assert probe.spin_until(lambda: plant.poll() is not None, timeout)
    graph.stop()
    return np.load(out)


def test_a_stamp_join_completes_each_stamp_once_refuses_older_ones_and_restarts_when_told():
    from flexarm_ros.common import StampJoin
    j = StampJoin(('m', 'g'))
    assert j.add('m', 0, 1.0) is None and j.add('g', 0, 2.0) == {'m': 1.0, 'g': 2.0}
    # sample 0 repeated (the lockstep start): no second completion
    assert j.repeated(0) and j.add('m', 0, 1.0) is None and j.add('g', 0, 2.0) is None
    assert j.add('m', 2, 3.0) is None and j.add('g', 2, 4.0) == {'m': 3.0, 'g': 4.0}
    # a stamp before the last one (a hand-made message: stamp 0) is refused, and what is
    # pending for the next sample is kept
    assert j.add('m', 4, 7.0) is None
    assert j.old(0) and j.add('g', 0, 5.0) is None and j.add('m', 0, 6.0) is None
    assert j.add('g', 4, 8.0) == {'m': 7.0, 'g': 8.0}
    # a restarted plant (announced on run_events) counts from 0 again: joined as before
    j.restart()
    assert j.add('g', 0, 5.0) is None and j.add('m', 0, 6.0) == {'m': 6.0, 'g': 5.0}


def test_lockstep_graph_reproduces_flexarm_simulate_and_is_deterministic(graph, tmp_path):
    first = _lockstep_run(graph, tmp_path / 'a.npz')
    second = _lockstep_run(graph, tmp_path / 'b.npz')
    res, _ = load_scenario(SCENARIO).run()
    assert len(first['t']) == len(res.t)
    np.testing.assert_allclose(first['theta_t'], res.theta_t[0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(first['command'], res.command[0], rtol=0, atol=1e-9)
    np.testing.assert_array_equal(first['theta_t'], second['theta_t'])
    assert int(first['guard_watchdog']) == 0


def test_lockstep_graph_with_the_wave_controller_reproduces_simulate(graph, tmp_path):
    sc = str(ROOT / 'config' / 'scenarios' / 'wave_carbon.yaml')
    rec = _lockstep_run(graph, tmp_path / 'w.npz', controller='wave_controller', scenario=sc)
    res, _ = load_scenario(sc).run()
    np.testing.assert_allclose(rec['theta_t'], res.theta_t[0], rtol=0, atol=1e-9)


def test_lockstep_graph_with_the_shaped_controller_reproduces_simulate(graph, tmp_path):
    sc = str(ROOT / 'config' / 'scenarios' / 'shaped_carbon.yaml')
    rec = _lockstep_run(graph, tmp_path / 's.npz', controller='shaped_controller', scenario=sc)
    res, _ = load_scenario(sc).run()
    np.testing.assert_allclose(rec['theta_t'], res.theta_t[0], rtol=0, atol=1e-9)


def test_lockstep_graph_with_the_lqr_controller_reproduces_simulate(graph, tmp_path):
    sc = str(ROOT / 'config' / 'scenarios' / 'lqr_carbon.yaml')
    rec = _lockstep_run(graph, tmp_path / 'q.npz', controller='lqr_controller', scenario=sc)
    res, _ = load_scenario(sc).run()
    np.testing.assert_allclose(rec['theta_t'], res.theta_t[0], rtol=0, atol=1e-9)


def test_lockstep_graph_with_the_adaptive_controller_reproduces_simulate(graph, tmp_path):
    sc = str(ROOT / 'config' / 'scenarios' / 'adaptive_carbon.yaml')
    graph.start('strain_torque_estimator', f'scenario:={sc}')
    graph.start('trajectory_server', f'scenario:={sc}', 'play_scenario:=true')
    graph.start('adaptive_controller', f'scenario:={sc}', 'estimator_source:=internal')
    out = tmp_path / 'ad.npz'
    plant = graph.start('plant_sim', f'scenario:={sc}', f'record_path:={out}',
                        'wait_for_subscribers:=1')
    plant.wait(120)
    graph.stop()
    rec = np.load(out)
    res, _ = load_scenario(sc).run()
    np.testing.assert_allclose(rec['theta_t'], res.theta_t[0], rtol=0, atol=1e-9)
    # the estimator accepted and the gains switched inside the run
    assert np.isfinite(res.logs['payload'][0, -1])


def _realtime_robust_loop(graph, probe, applied, out):
    """Start a realtime robust loop.

    Strain estimator, trajectory server, robust controller and a realtime plant (run
    until stopped, watchdog 0.05 s), once 0.5 s of samples were driven by the controller.
    """
    graph.start('strain_torque_estimator', f'scenario:={SCENARIO}', 'realtime_priority:=40')
    graph.start('trajectory_server', f'scenario:={SCENARIO}', 'play_scenario:=true',
                'realtime_priority:=40')
    ctrl = graph.start('robust_controller', f'scenario:={SCENARIO}', 'realtime_priority:=40')
    plant = graph.start('plant_sim', f'scenario:={SCENARIO}', f'record_path:={out}',
                        'mode:=realtime', 'duration:=90.0', 'watchdog_timeout:=0.05',
                        'realtime_priority:=40',
                        # a controller gap mid-move leaves the arm behind its reference:
                        # the tracking trip (0.5 rad) would then stop the swap tests
                        'limit_tracking_error:=10.0')
    assert probe.spin_until(lambda: nonzero_count(applied) >= 250, 60, [plant]), (
        f'plant exit code {plant.poll()}, controller {ctrl.poll()}: {len(applied)} samples '
        f'applied, {nonzero_count(applied)} non-zero')
    return ctrl, plant


def test_swapping_controllers_keeps_the_arm_safe_in_between(graph, probe, tmp_path):
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    from std_msgs.msg import Float64
    out = tmp_path / 'swap.npz'
    applied = probe.collect(Float64, 'motor_command/applied')
    diags = probe.collect(DiagnosticArray, '/diagnostics', field=None)
    # the first controller drives the arm for 0.5 s of samples ...
    first, plant = _realtime_robust_loop(graph, probe, applied, out)
    first.send_signal(signal.SIGINT)          # ... is stopped ...
    first.wait(10)
    graph.start('pid_controller', f'scenario:={SCENARIO}',     # ... another one starts
                'realtime_priority:=40')
    before = len(applied)
    assert probe.spin_until(lambda: nonzero_count(applied[before:]) >= 500, 60, [plant]), \
        sorted(set(_plant_levels(diags)))
    plant.send_signal(signal.SIGINT)          # the plant writes its record and ends
    plant.wait(30)
    rec = np.load(out)
    cmd = rec['command']
    # between the controllers the last command grew older than max_command_age: 0 V,
    # counted as stale (never applied late)
    assert int(rec['commands_stale']) > 0
    applied_age = rec['age'][rec['age'] >= 0]
    assert applied_age.max() <= int(rec['max_command_age'])
    # the longest run of 0 V is the swap (a loaded machine may add short watchdog blips)
    zero = np.concatenate([[0], (cmd == 0.0).astype(int), [0]])
    edges = np.diff(zero)
    starts, ends = np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0]
    longest = int(np.argmax(ends - starts))
    assert ends[longest] - starts[longest] > 0.5 / 0.002           # zero volts in between
    after = cmd[ends[longest]:]
    # taken over: the second controller's commands are applied (on a loaded machine the
    # realtime watchdog may still blank a few late samples, each one counted)
    assert np.count_nonzero(after) > 300 and np.count_nonzero(after) > 0.6 * len(after)
    assert np.all(np.abs(cmd) <= 2.0)
    # the stale commands were reported (WARN naming them); whether it clears to OK within
    # the run depends on the machine's load (OK needs < 1 % 0 V samples over the last
    # second), so the takeover is judged by the applied commands above
    assert any(lv == DiagnosticStatus.WARN and 'without a fresh command' in msg
               for lv, msg in _plant_levels(diags))
    assert all(arr.header.stamp.sec or arr.header.stamp.nanosec for arr in diags)


def test_param_set_is_refused_with_the_bound_and_applied_when_valid(graph, ros_env):
    graph.start('robust_controller', f'scenario:={SCENARIO}')

    def cli(*args):
        return subprocess.run([sys.executable, '-m', 'flexarm_ros.cli', 'param', *args,
                               '--timeout', '20'], env=ros_env, capture_output=True,
                              text=True, timeout=60)
    bad = cli('set', '/flexarm/robust_controller', 'mu', '1.5')
    assert bad.returncode == 1
    assert 'mu' in bad.stderr and '(0, 1)' in bad.stderr
    ok = cli('set', '/flexarm/robust_controller', 'mu', '0.8')
    assert ok.returncode == 0, ok.stderr
    got = cli('get', '/flexarm/robust_controller', 'mu')
    assert got.stdout.strip() == 'Double value is: 0.8'
    low = cli('set', '/flexarm/robust_controller', 'beta', '0.01')
    assert low.returncode == 1 and 'beta' in low.stderr and '>= a' in low.stderr


def test_a_mu_change_is_used_from_the_next_samples_of_a_running_loop(
        graph, probe, ros_env, tmp_path):
    import json
    from std_msgs.msg import Float64, String
    from flexarm_ros.common import LATCHED
    out = tmp_path / 'mu.npz'
    applied = probe.collect(Float64, 'motor_command/applied')
    status = probe.collect(String, 'robust_controller/status', LATCHED)
    for node in ('strain_torque_estimator', 'payload_estimator', 'trajectory_server',
                 'robust_controller'):
        graph.start(node, f'scenario:={SCENARIO}', 'play_scenario:=true')
    plant = graph.start('plant_sim', f'scenario:={SCENARIO}', f'record_path:={out}',
                        'wait_for_subscribers:=2', 'duration:=30.0')       # lockstep
    assert probe.spin_until(lambda: len(applied) >= 600, 120, [plant])
    k_before = len(applied)                   # the plant is at least this far
    cli = subprocess.Popen([sys.executable, '-m', 'flexarm_ros.cli', 'param', 'set',
                            '/flexarm/robust_controller', 'mu', '0.85', '--timeout', '20'],
                           env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                           text=True)
    graph.procs.append(cli)
    assert probe.spin_until(lambda: cli.poll() is not None, 60)     # keep counting meanwhile
    assert cli.returncode == 0, cli.stderr.read()
    assert probe.spin_until(lambda: status and json.loads(status[-1])['mu'] == 0.85, 20)
    # the status names the last sample the old gains answered
    k_after = round(json.loads(status[-1])['gains_after_stamp'] / 0.002)
    assert probe.spin_until(lambda: len(applied) >= k_after + 1000, 120, [plant])
    plant.send_signal(signal.SIGINT)
    plant.wait(30)
    rec = np.load(out)
    res, _ = load_scenario(SCENARIO, ['duration=30.0']).run()
    n = len(rec['command'])
    diff = np.abs(rec['command'] - res.command[0, :n])
    changed = np.nonzero(diff > 1e-9)[0]
    # mu = 0.6 (the scenario's) up to the sample the status names, a different command
    # from the next one on (lockstep: the same inputs; the probe's lag does not enter)
    assert len(changed) and k_before <= changed[0] == k_after + 1
    assert diff[changed[0]:].max() > 1e-6


def _children(pid):
    kids = []
    for d in os.listdir('/proc'):
        if d.isdigit():
            try:
                stat = open(f'/proc/{d}/stat').read()
            except OSError:
                continue
            if int(stat.rsplit(')', 1)[1].split()[1]) == pid:
                kids.append(int(d))
    return kids


def test_a_realtime_node_starts_its_planner_at_the_normal_policy_not_the_loops(graph, ros_env):
    # the controller's threads at SCHED_FIFO 40, those DDS starts later too (no
    # SCHED_RESET_ON_FORK); the planner it starts for a gain change's delay margin (seconds
    # of CPU) at SCHED_OTHER: at FIFO 40 on 2 cores it kept the controller from its samples
    # for over 0.2 s at every gain change
    ctrl = graph.start('robust_controller', f'scenario:={SCENARIO}', 'realtime_priority:=40')
    # the parameter services answer once the node is up (its policy set before them)
    cli = subprocess.run([sys.executable, '-m', 'flexarm_ros.cli', 'param', 'set',
                          '/flexarm/robust_controller', 'mu', '0.85', '--timeout', '60'],
                         env=ros_env, capture_output=True, text=True, timeout=120)
    assert cli.returncode == 0, cli.stderr
    policies = {os.sched_getscheduler(int(t)) for t in os.listdir(f'/proc/{ctrl.pid}/task')}
    if policies == {os.SCHED_OTHER}:
        pytest.skip('SCHED_FIFO refused on this machine (the node warned and ran on)')
    # every thread of the node, the ones made after the policy was set included
    assert policies == {os.SCHED_FIFO}, policies
    deadline = time.monotonic() + 60
    while not _children(ctrl.pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    kids = _children(ctrl.pid)
    assert kids, 'no planner process'
    assert all(os.sched_getscheduler(k) == os.SCHED_OTHER for k in kids)


def test_params_files_in_the_ros2_form_are_applied(graph, ros_env):
    pf = ROOT / 'config' / 'params' / 'pid_controller.yaml'
    graph.start('pid_controller', params_file=pf, ns='/arm2')
    got = subprocess.run([sys.executable, '-m', 'flexarm_ros.cli', 'param', 'get',
                          '/arm2/pid_controller', 'kv', '--timeout', '20'], env=ros_env,
                         capture_output=True, text=True, timeout=60)
    assert got.returncode == 0, got.stderr
    assert got.stdout.strip() == 'Double value is: 0.07447'


def test_the_derivative_filter_is_a_parameter_even_when_the_scenario_is_another_controllers(
        graph, ros_env):
    # ros2 launch sim.launch.yaml controller:=adaptive runs the adaptive controller on the
    # robust scenario: its tau (the node's default for another kind's scenario, 0.05 s)
    # must be there to tune
    graph.start('adaptive_controller', f'scenario:={SCENARIO}', ns='/arm4')

    def cli(*words):
        return subprocess.run([sys.executable, '-m', 'flexarm_ros.cli', 'param', *words,
                               '--timeout', '30'], env=ros_env, capture_output=True,
                              text=True, timeout=90)
    got = cli('get', '/arm4/adaptive_controller', 'tau')
    assert got.returncode == 0, got.stderr
    assert got.stdout.strip() == 'Double value is: 0.05'
    assert cli('set', '/arm4/adaptive_controller', 'tau', '0.04').returncode == 0
    assert cli('get', '/arm4/adaptive_controller', 'tau').stdout.strip() == \
        'Double value is: 0.04'


def test_node_list_prints_the_running_nodes_by_full_name_but_not_itself(graph, ros_env):
    graph.start('trajectory_server', f'scenario:={SCENARIO}', ns='/arm3')
    deadline = time.monotonic() + 120
    while True:                       # the node may still be starting on a loaded machine
        got = subprocess.run([sys.executable, '-m', 'flexarm_ros.cli', 'node', 'list'],
                             env=ros_env, capture_output=True, text=True, timeout=60)
        assert got.returncode == 0, got.stderr
        names = got.stdout.split()
        if '/arm3/trajectory_server' in names or time.monotonic() > deadline:
            break
    assert '/arm3/trajectory_server' in names
    assert not any('flexarm_node_list' in n for n in names)


def test_every_refused_parameter_change_says_which_parameter_and_why(graph, ros_env):
    for node in ('robust_controller', 'trajectory_server', 'plant_sim'):
        graph.start(node, f'scenario:={SCENARIO}')

    def cli(*args):
        return subprocess.run([sys.executable, '-m', 'flexarm_ros.cli', 'param', *args,
                               '--timeout', '20'], env=ros_env, capture_output=True,
                              text=True, timeout=60)
    traj, plant, ctrl = ('/flexarm/trajectory_server', '/flexarm/plant_sim',
                         '/flexarm/robust_controller')
    cases = [
        (('set', traj, 'inversion', 'bogus'), 'inversion must be one of none, beam, system'),
        (('set', traj, 'rule', 'bogus'), 'rule must be one of'),
        (('set', ctrl, 'nope', '1.0'), 'has no parameter nope (it has: a, beta,'),
        (('set', ctrl, 'mu', '7'), "Wrong parameter type, expected 'Type.DOUBLE' got "
                                   "'Type.INTEGER'"),
        (('set', ctrl, 'scenario', 'x.yaml'), 'read-only parameter: scenario'),
        (('set', plant, 'mode', 'realtime'), 'read-only parameter: mode'),
        (('set', plant, 'seed', '3'), 'read-only parameter: seed'),
        (('set', plant, 'payload', '-0.1'), 'payload'),
    ]
    for args, reason in cases:
        res = cli(*args)
        assert res.returncode == 1 and reason in res.stderr, (args, res.stderr)
    miss = cli('get', ctrl, 'nope')
    assert miss.returncode == 1 and "has no parameter 'nope'" in miss.stderr
    assert 'Traceback' not in miss.stderr
    names = cli('list', traj).stdout.split()
    assert {'t_f', 'alpha', 'delta', 'rule', 'vt', 'inversion', 'a', 'scenario'} <= set(names)
    # what was accepted is applied; a refused change left the old value
    assert cli('set', traj, 'rule', 'min-snap').returncode == 0
    assert cli('get', traj, 'rule').stdout.strip() == 'String value is: min-snap'
    assert cli('get', traj, 'inversion').stdout.strip() == 'String value is: none'


def test_payload_change_mid_run_is_estimated_again_and_the_gains_follow(graph, probe, ros_env):
    import json
    from std_msgs.msg import Float64, String
    from std_srvs.srv import Trigger
    from flexarm_core.control.adaptive import interpolate_gains
    from flexarm_ros.common import LATCHED
    sc = str(ROOT / 'config' / 'scenarios' / 'adaptive_carbon.yaml')
    payloads = probe.collect(Float64, 'payload', LATCHED)
    stds = probe.collect(Float64, 'payload/std')      # for a failure's message
    status = probe.collect(String, 'adaptive_controller/status', LATCHED)
    goal = probe.node.create_publisher(Float64, 'goal', 10)
    reset = probe.node.create_client(Trigger, 'payload_estimator/reset')
    # realtime, as the launch files start it (SCHED_FIFO 40): at the normal priority, other
    # work on the machine starved the estimator mid-move (a gap: no estimate in that move)
    rt = 'realtime_priority:=40'
    graph.start('strain_torque_estimator', f'scenario:={sc}', rt)
    graph.start('payload_estimator', f'scenario:={sc}', rt)
    graph.start('trajectory_server', f'scenario:={sc}', 'play_scenario:=true', rt)
    graph.start('adaptive_controller', f'scenario:={sc}', rt)
    plant = graph.start('plant_sim', f'scenario:={sc}', 'mode:=realtime', 'duration:=90.0',
                        'wait_for_subscribers:=2', 'watchdog_timeout:=0.1', rt)
    # the first manoeuvre (1 rad) gives the first estimate
    assert probe.spin_until(lambda: len(payloads) >= 1, 60, [plant])
    assert abs(payloads[0] / 0.06082 - 1) < 0.25
    cli = subprocess.run([sys.executable, '-m', 'flexarm_ros.cli', 'param', 'set',
                          '/flexarm/plant_sim', 'payload', '0.15023', '--timeout', '20'],
                         env=ros_env, capture_output=True, text=True, timeout=60)
    assert cli.returncode == 0, cli.stderr
    assert reset.wait_for_service(timeout_sec=20)
    fut = reset.call_async(Trigger.Request())
    rclpy.spin_until_future_complete(probe.node, fut, timeout_sec=20)
    assert fut.result().success
    msg = Float64()
    msg.data = 0.0                                   # move back: new motion to estimate
    after_reset = len(stds)
    goal.publish(msg)
    assert probe.spin_until(lambda: len(payloads) >= 2, 60, [plant]), (
        f'no estimate after the reset: {len(stds) - after_reset} window stds received, the '
        f"smallest {min([v for v in stds[after_reset:] if v >= 0], default='none')} kg")
    # the controller's gains follow the new estimate (Table 5.6 interpolation)
    kp_expected = float(interpolate_gains(payloads[-1])[0])
    assert probe.spin_until(
        lambda: status and json.loads(status[-1])['kp'] == pytest.approx(kp_expected, abs=1e-12),
        20, [plant])
    assert abs(payloads[-1] / 0.15023 - 1) < 0.25


def test_nan_commands_are_counted_and_never_applied(graph, ros_env, tmp_path):
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64
    out = tmp_path / 'nan.npz'
    plant = graph.start('plant_sim', f'scenario:={SCENARIO}', f'record_path:={out}',
                        'duration:=0.2', 'wait_for_subscribers:=1')
    rclpy.init()
    node = rclpy.create_node('nan_controller', namespace='/flexarm')
    pub = node.create_publisher(Float64, 'motor_command', 50)

    def answer(_msg):
        m = Float64()
        m.data = float('nan')
        pub.publish(m)
    node.create_subscription(JointState, 'joint_states', answer, 50)
    try:
        deadline = time.monotonic() + 60
        while plant.poll() is None and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    plant.wait(10)
    rec = np.load(out)
    assert np.all(rec['command'] == 0.0)
    assert int(rec['guard_non_finite']) == len(rec['t'])


def test_an_unanswered_sample_0_is_published_again_and_answered_once(graph, probe, tmp_path):
    from geometry_msgs.msg import WrenchStamped
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64
    out = tmp_path / 'retry.npz'
    graph.start('strain_torque_estimator', f'scenario:={SCENARIO}')
    torques = probe.collect(WrenchStamped, 'coupling_torque', field=None)
    samples = probe.collect(JointState, 'joint_states', field=None)
    pub = probe.node.create_publisher(Float64, 'motor_command', 50)
    lost = []

    def at_zero(msgs, value):
        return [value(m) for m in msgs if m.header.stamp.sec == 0 and m.header.stamp.nanosec == 0]

    def answer(msg):                     # a controller whose first answer gets lost
        if msg.header.stamp.sec == 0 and msg.header.stamp.nanosec == 0:
            if not lost:
                lost.append(msg)
                return
            # and that answers sample 0 only once the estimator's torque of it has come (as
            # a controller joining m and g does): the probe's reader of coupling_torque is
            # matched to the estimator's writer by nothing the plant waits for, and a loaded
            # CI machine matched it after the copies of sample 0 (seen once: no torque of
            # sample 0 received); the plant publishes sample 0 again until answered
            if not at_zero(torques, lambda m: m):
                return
        m = Float64()
        m.data = 0.1
        pub.publish(m)
    probe.node.create_subscription(JointState, 'joint_states', answer, 50)
    # the estimator discovered before the plant starts (the plant waits for the matching of
    # every subscriber the graph knows of; one a loaded machine starts late it cannot know)
    assert probe.spin_until(lambda: probe.node.count_subscribers('strain_gauge/raw') >= 1, 90)
    plant = graph.start('plant_sim', f'scenario:={SCENARIO}', f'record_path:={out}',
                        'duration:=0.2', 'wait_for_subscribers:=2')
    assert probe.spin_until(lambda: plant.poll() is not None, 90)
    probe.spin_for(0.5)
    rec = np.load(out)
    retries = int(rec['start_retries'])
    assert retries >= 1
    assert len(rec['t']) == 101 and np.all(rec['command'] == 0.1)   # no sample lost or 0 V

    # the plant sent sample 0 again unchanged; the estimator answered every copy it got
    # (maybe not the first: its endpoints may match late) alike, and each later sample at
    # most once, in order: its keep-last reader takes the newest raw sample, so under load
    # it may skip one the plant (answered here by the probe, not waiting for the estimator)
    # has already superseded (seen once in a loaded run: 99 of 100)
    js0 = at_zero(samples, lambda m: m.position[0])
    g0 = at_zero(torques, lambda m: m.wrench.torque.z)
    assert len(js0) == retries + 1 and len(set(js0)) == 1
    assert 1 <= len(g0) <= retries + 1 and len(set(g0)) == 1
    from flexarm_ros.common import stamp_ns
    later = [stamp_ns(m.header.stamp) for m in torques if stamp_ns(m.header.stamp) > 0]
    assert later == sorted(set(later))                      # once each, never an older one
    assert 50 <= len(later) <= 100                          # (one that stopped: none)


def test_two_controllers_at_once_are_refused_naming_both(graph, probe, tmp_path):
    from diagnostic_msgs.msg import DiagnosticArray
    diags = probe.collect(DiagnosticArray, '/diagnostics', field=None)
    out = tmp_path / 'two.npz'
    graph.start('robust_controller', f'scenario:={SCENARIO}')
    # the plant starts once the joint_states readers of both controllers and of the payload
    # estimator are matched, and both controllers' command publishers (a controller offers
    # its publisher once its inputs are matched; the settle time alone would leave the
    # second one to timing): from sample 0 the plant knows both publishers
    rec = _lockstep_run(graph, out, controller='pid_controller', probe=probe, subscribers=3,
                        extra=('duration:=0.2', 'watchdog_timeout:=0.2',
                               'wait_for_publishers:=2'))
    assert np.all(rec['command'] == 0.0)
    assert int(rec['guard_refused_multiple_publishers']) == len(rec['t'])
    probe.spin_until(lambda: any('more than one' in m for _, m in _plant_levels(diags)), 10)
    refusals = [m for _, m in _plant_levels(diags) if 'more than one' in m]
    assert refusals and all(n in refusals[0] for n in
                            ('/flexarm/robust_controller', '/flexarm/pid_controller'))


def test_a_command_beyond_the_range_is_saturated_and_counted(graph, probe):
    from diagnostic_msgs.msg import DiagnosticArray
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64
    diags = probe.collect(DiagnosticArray, '/diagnostics', field=None)
    applied = probe.collect(Float64, 'motor_command/applied')
    cmd = probe.node.create_publisher(Float64, 'motor_command', 10)
    # the probe is the controller: 5 V on the carbon rig's +-2 V motor at every sample
    probe.node.create_subscription(JointState, 'joint_states',
                                   lambda _m: cmd.publish(Float64(data=5.0)), 10)
    plant = graph.start('plant_sim', f'scenario:={SCENARIO}', 'mode:=realtime',
                        'duration:=0.0', 'wait_for_subscribers:=1',
                        'limit_saturation_time:=1000.0', 'limit_motor_angle:=1000.0',
                        'limit_deflection:=10.0', 'limit_motor_speed:=1000.0')
    assert probe.spin_until(lambda: sum(v == 2.0 for v in applied) >= 200, 60, [plant])
    assert all(v in (0.0, 2.0) for v in applied)          # 2 V, or 0 V before a command
    probe.spin_until(lambda: False, 1.5)                  # a 1 Hz report with the count
    counts = [int({kv.key: kv.value for kv in st.values}['saturated'])
              for arr in diags for st in arr.status if st.name == 'plant_sim: motor command']
    assert max(counts) >= 100


def _plant_levels(diags):
    """(level, message) of the plant's statuses in a list of DiagnosticArray messages."""
    return [(st.level, st.message) for arr in diags for st in arr.status
            if st.name == 'plant_sim: motor command']


def test_watchdog_zeroes_the_command_when_the_controller_dies(graph, probe, tmp_path):
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    from std_msgs.msg import Float64
    out = tmp_path / 'wd.npz'
    applied = probe.collect(Float64, 'motor_command/applied')
    diags = probe.collect(DiagnosticArray, '/diagnostics', field=None)
    # the manoeuvre is running (0.5 s of samples driven by the controller) ...
    ctrl, plant = _realtime_robust_loop(graph, probe, applied, out)
    ctrl.kill()                      # ... when the controller dies (SIGKILL)
    ctrl.wait()
    _shm_clean(graph.env)
    before = len(applied)
    assert probe.spin_until(lambda: len(applied) - before >= 500, 30, [plant])
    plant.send_signal(signal.SIGINT)
    plant.wait(30)
    rec = np.load(out)
    # the dead controller's last command grew older than max_command_age: held that long,
    # then 0 V for every later sample, each counted stale
    assert int(rec['commands_stale']) > 400
    assert rec['age'].max() <= int(rec['max_command_age'])
    # the last half second: nothing but 0 V applied
    tail = rec['command'][rec['t'] > rec['t'][-1] - 0.5]
    assert len(tail) > 100 and np.all(tail == 0.0)
    # and the fault is reported on /diagnostics
    levels = _plant_levels(diags)
    assert any(lv == DiagnosticStatus.WARN and 'without a fresh command' in msg
               for lv, msg in levels)


def test_a_stalled_realtime_plant_skips_the_lost_ticks_instead_of_bursting(graph, probe,
                                                                           tmp_path):
    from std_msgs.msg import Float64
    from sensor_msgs.msg import JointState
    out = tmp_path / 'stall.npz'
    # a command publisher (the probe) lets the plant start; 0 V from its watchdog after
    probe.node.create_publisher(Float64, 'motor_command', 10)
    seen = probe.collect(JointState, 'joint_states', field=None)
    plant = graph.start('plant_sim', f'scenario:={SCENARIO}', f'record_path:={out}',
                        'mode:=realtime', 'duration:=3.0', 'wait_for_subscribers:=0',
                        'settle_time:=0.5')
    assert probe.spin_until(lambda: len(seen) >= 250, 60, [plant])
    plant.send_signal(signal.SIGSTOP)         # the process stalls for 0.3 s ...
    time.sleep(0.3)
    plant.send_signal(signal.SIGCONT)         # ... and resumes
    assert plant.wait(60) == 0
    rec = np.load(out)
    dt = 0.002
    # every sample of the run is there, on the simulated clock k T
    assert len(rec['t']) == int(round(3.0 / dt)) + 1
    np.testing.assert_allclose(np.diff(rec['t']), dt, rtol=0, atol=1e-12)
    gaps = np.diff(rec['wall'])
    assert int(rec['overruns']) >= 1 and gaps.max() >= 0.25
    # after the stall the ticks go on at the sample rate: no burst of the ~150 lost ticks
    # (a catching-up loop would publish them back to back, < 0.5 ms apart).  A tick woken
    # late by a busy machine is followed by one short gap; a burst is a run of them
    short = np.concatenate([[0], (gaps < 0.25 * dt).astype(int), [0]])
    edges = np.flatnonzero(np.diff(short))
    longest = int(np.max(edges[1::2] - edges[::2])) if len(edges) else 0
    assert longest < 10, f'{longest} ticks back to back'


def test_the_strain_estimator_takes_joint_states_only_for_a_tip_listener(graph, probe):
    from sensor_msgs.msg import JointState
    strain = graph.start('strain_torque_estimator', f'scenario:={SCENARIO}')
    # the node is up (its raw gauge subscription is in the graph) ...
    assert probe.spin_until(lambda: probe.subscribers('strain_gauge/raw') >= 1, 60, [strain])
    probe.spin_for(1.0)                   # ... and, with nobody listening to the tip, it
    assert probe.subscribers('joint_states') == 0        # has no joint_states subscription
    probe.collect(JointState, 'tip/joint_states', field=None)
    assert probe.spin_until(lambda: probe.subscribers('joint_states') == 1, 30, [strain])


def test_the_open_loop_controller_on_the_graph_and_the_plants_seeded_gauge_noise(graph, tmp_path):
    sc = str(ROOT / 'config' / 'scenarios' / 'ch3_inversion_digital.yaml')
    runs = {}
    for name, noise in (('a', 0.0), ('b', 0.01), ('c', 0.01)):
        graph.start('strain_torque_estimator', f'scenario:={sc}')
        graph.start('trajectory_server', f'scenario:={sc}', 'play_scenario:=true')
        graph.start('open_loop_controller', f'scenario:={sc}')
        plant = graph.start('plant_sim', f'scenario:={sc}', f'record_path:={tmp_path / name}.npz',
                            'wait_for_subscribers:=1', f'noise_std:={noise}', 'seed:=7')
        plant.wait(120)
        graph.stop()
        runs[name] = np.load(tmp_path / f'{name}.npz')
    # noise-free: the open-loop system inversion on the graph is flexarm simulate's run
    res, _ = load_scenario(sc, ['noise.strain_std=0.0']).run()
    np.testing.assert_allclose(runs['a']['theta_t'], res.theta_t[0], rtol=0, atol=1e-9)
    # noise_std on the gauge: the reading less its noise-free part (gain x torque + offset,
    # fitted here by least squares on run a) has the std asked for, within 3/sqrt(2N) of it
    g, raw = runs['a']['g_coup'], runs['a']['gauge']
    gain, offset = np.polyfit(g, raw, 1)
    assert np.max(np.abs(raw - (gain * g + offset))) < 1e-9 * abs(gain)
    b = runs['b']
    noise = (b['gauge'] - (gain * b['g_coup'] + offset)) / gain
    n = len(noise)
    assert np.std(noise) == pytest.approx(0.01, rel=3 / np.sqrt(2 * n))
    assert abs(np.mean(noise)) < 3 * 0.01 / np.sqrt(n)
    # the seed makes the noise reproducible: the same seed, the same readings
    np.testing.assert_array_equal(b['gauge'], runs['c']['gauge'])


def test_the_nonlinear_plant_publishes_its_tip_radius_2_66_on_the_ground_truth(
        graph, probe, tmp_path):
    from sensor_msgs.msg import JointState
    sc = str(ROOT / 'config' / 'scenarios' / 'ch6_force_waves.yaml')
    gt = probe.collect(JointState, 'ground_truth/joint_states', field=None)
    graph.start('strain_torque_estimator', f'scenario:={sc}')
    graph.start('trajectory_server', f'scenario:={sc}', 'play_scenario:=true')
    graph.start('wave_controller', f'scenario:={sc}')
    plant = graph.start('plant_sim', f'scenario:={sc}', 'duration:=3.0',
                        f'record_path:={tmp_path / "nl.npz"}', 'wait_for_subscribers:=1')
    assert plant.wait(120) == 0
    probe.spin_until(lambda: False, 1.0)
    graph.stop()
    assert len(gt) > 500
    # Table 2.6: l = 1 m, gamma = 0.4462; (2.66) rho_t = l cos(gamma (theta_t - theta_m))
    bent = 0
    for m in gt:
        names = list(m.name)
        assert names == ['motor', 'tip', 'tip_radius']
        d = m.position[1] - m.position[0]
        assert m.position[2] == pytest.approx(1.0 * np.cos(0.4462 * d), rel=1e-12)
        bent += abs(d) > 0.01
    assert bent > 100                                   # the beam did bend
