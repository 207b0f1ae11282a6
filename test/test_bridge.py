"""hardware_bridge over a real byte stream to the rig emulator.

The protocol itself: test_rig_protocol.py.
"""

from pathlib import Path
import signal
import sys
import time

import numpy as np
import pytest


ROOT = Path(__file__).resolve().parent.parent
SCENARIO = str(ROOT / 'config' / 'scenarios' / 'robust_carbon.yaml')
# the loop through the bridge: the chapter 5 PD (ts = 1 s) tolerates the realtime latency
LOOP = str(ROOT / 'config' / 'scenarios' / 'adaptive_carbon.yaml')

rclpy = pytest.importorskip('rclpy')
from flexarm_ros.graph.launch_file import launch_text  # noqa: E402
from flexarm_ros.graph.processes import popen, start_node, stop_all  # noqa: E402
from rosprobe import nonzero_count  # noqa: E402


def _emulator(env, tmp_path, *extra, scenario=SCENARIO, max_command_age=3):
    """The emulated rig on a port; its firmware's age rule at ``max_command_age`` samples.

    The firmware refuses a command answering a sample more than that before its own
    (test_rig_protocol): the default, 3, as a rig runs.  Off (a huge limit) only where a
    test needs the arm driven whatever the machine's load (an unstable loop to trip, an
    experiment to record): with the suite running beside, the host answers the rig tens of
    samples late, and without the rule a loop that tolerates 6 went unstable at rest.
    """
    port_file = tmp_path / 'port'
    proc = popen([sys.executable, '-m', 'flexarm_ros.cli', 'rig-emulator', scenario,
                  '--port-file', str(port_file), '--record', str(tmp_path / 'rig.npz'),
                  '--max-command-age', str(max_command_age), *extra], env, 'rig-emulator')
    deadline = time.monotonic() + 60
    while not port_file.exists() and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    assert port_file.exists(), 'the emulator did not announce its port'
    return proc, port_file.read_text().strip()


LATE = 5
"""Samples (10 ms) after which the command in force on the rig counts as late."""


def _divergence_reports(diags):
    return [st for arr in diags for st in arr.status
            if st.name == 'hardware_bridge: rig link' and st.message.startswith('divergence')]


@pytest.mark.parametrize('link', ['tcp', 'pty', 'tcp-one-process'])
def test_the_graph_drives_the_emulated_rig_through_the_bridge(env, probe, tmp_path, link):
    from diagnostic_msgs.msg import DiagnosticArray
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64
    diags = probe.collect(DiagnosticArray, '/diagnostics', field=None)

    def tripped():
        return bool(_divergence_reports(diags))
    procs = []
    try:
        emu, port = _emulator(env, tmp_path, *(['--pty'] if link == 'pty' else []),
                              scenario=LOOP)
        procs.append(emu)
        applied = probe.collect(Float64, 'motor_command/applied')
        tip: list[float] = []
        probe.node.create_subscription(JointState, 'tip/joint_states',
                                       lambda m: tip.append(m.position[0]), 1000)
        goal = probe.node.create_publisher(Float64, 'goal', 10)
        sc = f'scenario:={LOOP}'
        nodes = ('strain_torque_estimator', 'trajectory_server', 'adaptive_controller')
        if link == 'tcp-one-process':      # the bridge and the graph in one process
            desc = tmp_path / 'graph.launch.yaml'
            desc.write_text(launch_text([
                *({'exec': n, 'params': {'scenario': LOOP}} for n in nodes),
                {'exec': 'hardware_bridge', 'params': {'scenario': LOOP, 'port': port}}]))
            bridge = popen([sys.executable, '-m', 'flexarm_ros.cli', 'launch', str(desc),
                            '--single-process'], env, 'launch')
        else:
            for node in nodes:
                procs.append(start_node(env, node, [sc]))
            bridge = start_node(env, 'hardware_bridge', [sc, f'port:={port}'])
        procs.append(bridge)
        # the server holds the arm where it is until a goal (the rig runs from its first
        # frame: a scenario's move played from its start would begin before a loaded machine
        # has the controller up, and the tracking trip would, rightly, stop it)
        # the loop closes (the controller's commands reach the rig) ...
        assert probe.spin_until(lambda: nonzero_count(applied) >= 500 or tripped(), 90,
                                [emu, bridge])
        if not tripped():
            assert probe.spin_until(lambda: goal.get_subscription_count() >= 1, 30)
            goal.publish(Float64(data=0.5))   # ... then a goal: 0 -> 0.5 rad in 1 s
            n0 = len(applied)
            # 5 s of rig time, then (the machine's stalls can delay the move) until the tip
            # estimate (2.68) has been within the band for the last 0.5 s
            assert probe.spin_until(lambda: len(applied) >= n0 + 2500, 60, [emu, bridge])
            settled = probe.spin_until(lambda: tripped() or len(tip) > 250 and
                                       max(abs(v - 0.5) for v in tip[-250:]) < 0.01, 30,
                                       [emu, bridge])
        probe.spin_until(lambda: False, 1.0)  # a second of rig time after a trip, if any
        emu.send_signal(signal.SIGINT)
        emu.wait(30)
    finally:
        stop_all(procs)
    rec = np.load(tmp_path / 'rig.npz')
    assert np.max(np.abs(rec['command'])) <= 2.0        # within the platform's range
    assert int(rec['guard_non_finite']) == 0
    lag = rec['lag'][rec['lag'] >= 0]
    late = float(np.mean(lag > LATE))
    starved = int(rec['guard_watchdog'])     # samples the rig's own watchdog put 0 V on
    if not tripped():
        tail = rec['theta_t'][-250:]                  # the last 0.5 s of rig time
        if np.all(np.abs(tail - 0.5) < 0.02):          # the tip settled on the new goal
            return
        # not settled and no trip: accepted only where the rig was starved of commands
        # (its firmware watchdog put 0 V on the motor, or more than 10 % of its samples ran
        # under a command older than 10 ms): a loop not served in time cannot track, and
        # realtime promises the safe output, not tracking; otherwise a failure of the loop
        assert starved > 0 or late > 0.10, (
            f'the tip is {np.max(np.abs(tail - 0.5)):.3f} rad off the goal in the last 0.5 s '
            f'(tip estimate settled: {settled}) with {late:.1%} of the commands later than '
            f'{LATE} samples, the longest {lag.max():.0f}, and no watchdog 0 V on the rig')
        assert np.max(np.abs(rec['theta_t'])) < 2.0    # and the arm never ran away
        return
    # realtime promises safety, not tracking, on a machine that cannot serve the loop in
    # time: the bridge's divergence trip (seen at 3x CPU overload, the loop unstable on
    # late commands) put 0 V on the rig, latched to the end.  Accepted only where the rig
    # saw the loop served late: more than 10 % of its samples under a command older than
    # 10 ms (measured: 5-10 % here when quiet, 5-20 % with a CPU hog per core, 19-26 % at
    # 3x overload); a divergence without that is a failure of the loop
    assert np.all(rec['command'][-400:] == 0.0)
    assert late > 0.10, (f'diverged with {late:.1%} of the commands later than {LATE} '
                         f'samples: {_divergence_reports(diags)[0].message}')


def test_the_bridge_never_sends_nan_and_the_rig_stops_when_the_bridge_dies(env, probe,
                                                                           tmp_path):
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64
    procs = []
    try:
        emu, port = _emulator(env, tmp_path, '--duration', '60')   # runs on without a host
        procs.append(emu)
        bridge = start_node(env, 'hardware_bridge', [f'scenario:={SCENARIO}', f'port:={port}'])
        procs.append(bridge)
        cmd = probe.node.create_publisher(Float64, 'motor_command', 50)
        seen = probe.collect(JointState, 'joint_states', field=None)

        def nan_answer(_msg):
            m = Float64()
            m.data = float('nan')
            cmd.publish(m)
        probe.node.create_subscription(JointState, 'joint_states', nan_answer, 50)
        assert probe.spin_until(lambda: len(seen) >= 500, 90, [emu, bridge])
        bridge.kill()                                  # the host dies: no 0 V from it
        bridge.wait()
        time.sleep(1.0)                                # the firmware watchdog takes over
        emu.send_signal(signal.SIGINT)
        emu.wait(30)
    finally:
        stop_all(procs)
    rec = np.load(tmp_path / 'rig.npz')
    assert np.all(rec['command'] == 0.0)              # NaN never reached the motor
    assert int(rec['guard_non_finite']) == 0          # the bridge refused it, not the rig
    assert len(rec['t']) > 600                         # and the rig ran on, at 0 V


def test_two_controllers_on_the_bridge_get_0_v_sent(env, probe, tmp_path):
    from diagnostic_msgs.msg import DiagnosticArray
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64
    diags = probe.collect(DiagnosticArray, '/diagnostics', field=None)

    def refusals():
        return [st.message for arr in diags for st in arr.status
                if st.name == 'hardware_bridge: rig link' and st.message.startswith('more than')]
    procs = []
    try:
        emu, port = _emulator(env, tmp_path, '--duration', '60', scenario=LOOP)
        procs.append(emu)
        applied = probe.collect(Float64, 'motor_command/applied')
        samples = probe.collect(JointState, 'joint_states', field=None)
        sc = f'scenario:={LOOP}'
        # no move (the server holds the arm until a goal): while the second controller is
        # not yet discovered the first drives, and a move would saturate it or leave the
        # arm behind once both are refused: those trips (correctly) would take the
        # diagnostic message first
        for node in ('strain_torque_estimator', 'trajectory_server', 'adaptive_controller',
                     'pid_controller'):
            procs.append(start_node(env, node, [sc]))
        bridge = start_node(env, 'hardware_bridge', [sc, f'port:={port}',
                                                     'limit_tracking_error:=10.0'])
        procs.append(bridge)
        # the bridge names both publishers on /diagnostics ...
        assert probe.spin_until(lambda: bool(refusals()), 90, [emu, bridge])
        n0, k0 = len(applied), len(samples)
        assert probe.spin_until(lambda: len(samples) >= k0 + 1200, 60, [emu, bridge])
        emu.send_signal(signal.SIGINT)
        emu.wait(30)
    finally:
        stop_all(procs)
    assert 'adaptive_controller' in refusals()[-1] and 'pid_controller' in refusals()[-1]
    # ... and from then on neither drives the motor (before the second one is discovered,
    # the first is a single controller and is obeyed): the last second sent 0 V only
    assert len(applied) > n0 + 100 and np.count_nonzero(applied[-100:]) == 0
    cmd = np.load(tmp_path / 'rig.npz')['command']
    last = np.nonzero(cmd)[0]
    assert len(cmd) - (last[-1] + 1 if len(last) else 0) >= 1000     # >= 2 s at 0 V


def test_an_unstable_loop_trips_the_bridge_to_0_v_on_the_rig_latched_until_reset(
        env, probe, tmp_path):
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    diags = probe.collect(DiagnosticArray, '/diagnostics', field=None)

    def link():
        return [(st.level, st.message) for arr in diags for st in arr.status
                if st.name == 'hardware_bridge: rig link']
    procs = []
    try:
        emu, port = _emulator(env, tmp_path, '--duration', '0', max_command_age=10 ** 6)
        procs.append(emu)
        sc = f'scenario:={SCENARIO}'
        # no move: the arm held where it is; the loop diverges from the noise alone (its
        # deadline -1: the bridge applies only commands answering its newest sample)
        for node in ('strain_torque_estimator', 'trajectory_server'):
            procs.append(start_node(env, node, [sc]))
        # the chapter 4 PD on the tip with the wrong sign of gain: kp = +3 diverges
        procs.append(start_node(env, 'pid_controller', [sc, 'kp:=3.0']))
        bridge = start_node(env, 'hardware_bridge', [sc, f'port:={port}'])
        procs.append(bridge)

        def tripped():
            return any(lv == DiagnosticStatus.ERROR and msg.startswith('divergence')
                       for lv, msg in link())
        assert probe.spin_until(tripped, 120, [emu, bridge])
        # latched: still ERROR 1.5 s later (the bridge answering every sample with 0 V)
        probe.reset_after_latched_trip(diags, 'hardware_bridge: rig link',
                                       'hardware_bridge/reset')
        emu.send_signal(signal.SIGINT)
        emu.wait(30)
    finally:
        stop_all(procs)
    rec = np.load(tmp_path / 'rig.npz')
    cmd = rec['command']
    # on the rig: driven (saturating) before the trip, 0 V for the 1.5 s it was held
    assert np.count_nonzero(cmd) > 10
    first = next(st for arr in diags for st in arr.status
                 if st.name == 'hardware_bridge: rig link' and st.message.startswith('divergence'))
    trip = int(dict((kv.key, kv.value) for kv in first.values)['trip_sample'])
    # The report names the rig's sample (its counter) at which the bridge tripped.  The rig
    # runs ahead of the bridge by the frames in flight (more under load: 70 samples seen
    # with a busy loop per core and a report run beside), and the commands the bridge sent
    # before the trip still arrive and apply until the trip's 0 V frame does.  A COMMAND
    # frame carries the sample it answers (a 0 V frame the bridge's newest), and the rig
    # records each sample's lag behind that: ``k - lag`` is the frame's sample.  What the
    # bridge promises: no nonzero command answering a sample after the trip drives the rig
    # (the trip check and the frame it decides go out together), and from the first 0 V
    # frame the bridge sent at or after the trip, 0 V is held.
    k = np.arange(len(cmd))
    frame_of = k - rec['lag']
    late = np.nonzero((k >= trip) & (frame_of > trip) & (cmd != 0.0))[0]
    assert len(late) == 0, (trip, late[:5], cmd[late[:5]])
    zero = int(np.nonzero((k >= trip) & (frame_of >= trip) & (cmd == 0.0))[0][0])
    held = cmd[zero:zero + 500]                            # 1 s of the 1.5 s latched trip
    assert len(held) == 500 and np.all(held == 0.0), (zero, len(cmd), held[held != 0][:5])


IDENTIFY = str(ROOT / 'config' / 'scenarios' / 'identify_carbon.yaml')


def test_the_arm_is_identified_from_a_bag_recorded_through_the_bridge(env, probe, tmp_path,
                                                                      capsys):
    # the identification experiment in real time as README's "Bring up your own arm" runs
    # it: the emulated rig, the bridge, the motor PD, the recorder, and the trajectory
    # server's ~/identify from where the arm holds; then flexarm identify on the bag
    import json
    import re
    from std_msgs.msg import Float64, String
    from std_srvs.srv import Trigger
    from flexarm_ros.cli import main as flexarm
    from flexarm_ros.nodes.recorder import LATCHED
    bag = tmp_path / 'experiment'
    status = probe.collect(String, 'recorder/status', LATCHED)
    applied = probe.collect(Float64, 'motor_command/applied')
    procs = []
    try:
        emu, port = _emulator(env, tmp_path, scenario=IDENTIFY, max_command_age=10 ** 6)
        procs.append(emu)
        sc = f'scenario:={IDENTIFY}'
        procs.append(start_node(env, 'recorder', [f'bag_path:={bag}', sc, 'topics:=['
                                                  'joint_states,strain_gauge/raw,'
                                                  'motor_command/applied,'
                                                  'motor_command/applied_stamped]']))
        assert probe.spin_until(lambda: bool(status), 60, procs)
        for node in ('strain_torque_estimator', 'trajectory_server', 'open_loop_controller'):
            procs.append(start_node(env, node, [sc]))
        bridge = start_node(env, 'hardware_bridge', [sc, f'port:={port}'])
        procs.append(bridge)
        # the loop holds the arm (commands flow), then the experiment is asked for
        assert probe.spin_until(lambda: len(applied) >= 250, 90, [emu, bridge])
        cli = probe.node.create_client(Trigger, 'trajectory_server/identify')
        assert cli.wait_for_service(timeout_sec=30)
        fut = cli.call_async(Trigger.Request())
        assert probe.spin_until(fut.done, 30, [emu, bridge])
        assert fut.result().success, fut.result().message
        # 22.2 s of moves and rests after a 0.5 s lead, then a second more
        n0 = len(applied)
        assert probe.spin_until(lambda: len(applied) >= n0 + int(23.7 / 0.002), 120,
                                [emu, bridge])
    finally:
        stop_all(procs)                    # SIGINT: the recorder closes the bag
    rec = np.load(tmp_path / 'rig.npz')
    lag = rec['lag'][rec['lag'] >= 0]
    late = float(np.mean(lag > LATE))
    # the bag's stamped command is what drove the rig, sample by sample (its own record; f32)
    from flexarm_ros.cli.bag import read_bag
    data, _ = read_bag(bag)
    st = data['motor_command/applied_stamped']
    k = np.round(st['t'] / 0.002).astype(int)
    assert len(k) > 0.8 * int(23.7 / 0.002) and np.all(k < len(rec['command']))
    np.testing.assert_allclose(st['motor_effort'], rec['command'][k], rtol=1e-6, atol=1e-9)
    capsys.readouterr()
    assert flexarm(['identify', str(bag), '--json', '--beam', 'massless']) == 0
    found = json.loads(capsys.readouterr().out)
    # the base comes from the scenario the recorder noted; the anchor is its km
    assert found['anchor'] == 'km' and found['base_platform'] == 'carbon_fibre'
    from flexarm_core.scenario import load_scenario
    s = load_scenario(IDENTIFY)
    p = s.platform
    w0 = (p.link.stiffness / (s.payload * p.link.length ** 2)) ** 0.5       # (2.41)
    # over real time a command reaches the rig 0-5 samples after the sample it answers (more
    # on a loaded machine); the fit reads the rig's own report of what it applied (above),
    # not the commands as sent (10-20 % of the samples were under another command than the
    # bag's receive times said, quiet; more loaded: confident wrong payloads).  What the
    # fit promises is honesty: every value within 4 of its standard errors of the truth and
    # within 10 % of it, or named in a warning
    assert 0 <= found['fit']['motor']['delay'] <= 10
    # the method's own error: the reported standard errors include the replays' type-B term
    # (identification.method_error), but the replays do not have what real time adds (a
    # command's interval jitters by the rig's clock); the same experiment simulated without
    # gauge noise (the encoder still quantised) gives the fit's own error apart (measured:
    # jm -0.035 %), which is allowed on top
    quiet = tmp_path / 'noise_free'
    assert flexarm(['simulate', IDENTIFY, '--set', 'noise.strain_variance=0', '--bag',
                    str(quiet)]) == 0
    capsys.readouterr()
    assert flexarm(['identify', str(quiet), '--json', '--beam', 'massless']) == 0
    method = json.loads(capsys.readouterr().out)
    text = ' '.join(found['warnings'])
    for key, true in (('payload', s.payload), ('stiffness', p.link.stiffness),
                      ('jm', p.actuator.jm), ('nu', p.actuator.nu)):
        est = found[key]
        bias = abs(method[key]['value'] - true)
        close = abs(est['value'] - true) <= min(4 * est['std'] + bias, 0.1 * abs(true))
        flagged = re.search(rf'\b{key}\b', text) is not None
        assert close or flagged, (key, late, est, true, found['warnings'])
    # the link's values come from the gauge and the encoder alone (no timing): as offline
    est = found['natural_frequency']
    assert abs(est['value'] - w0) <= 4 * est['std'] and est['std'] < 5e-3 * w0, est
