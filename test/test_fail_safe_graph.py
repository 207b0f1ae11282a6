"""Fail safe on the running graph: real node processes over DDS on a reserved domain."""

import math
from pathlib import Path
import signal
import time

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')

from flexarm_ros.graph.processes import start_node, stop_all  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = str(ROOT / 'config' / 'scenarios' / 'robust_carbon.yaml')
# a loop that holds in realtime across processes on a loaded machine: the chapter 5 PD
# (ts = 1 s); the carbon robust gains do not tolerate the extra delay (docs/chapter4.md)
REALTIME = str(ROOT / 'config' / 'scenarios' / 'adaptive_carbon.yaml')


def stamp_s(stamp) -> float:
    """A builtin_interfaces Time in seconds."""
    return stamp.sec + stamp.nanosec * 1e-9


@pytest.fixture()
def procs():
    running = []
    yield running
    stop_all(running, timeout=15)


def _statuses(diags, name):
    return [(st.level, st.message) for arr in diags for st in arr.status if st.name == name]


def test_an_unstable_loop_trips_the_plant_to_0_v_latched_until_reset(env, probe, procs,
                                                                     tmp_path):
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    out = tmp_path / 'trip.npz'
    diags = probe.collect(DiagnosticArray, '/diagnostics', field=None)
    sc = f'scenario:={SCENARIO}'
    for node in ('strain_torque_estimator', 'payload_estimator', 'trajectory_server'):
        procs.append(start_node(env, node, [sc, 'play_scenario:=true']))
    # the chapter 4 PD on the tip with the wrong gain: kp = +3 diverges (tested offline)
    procs.append(start_node(env, 'pid_controller', [sc, 'kp:=3.0']))
    plant = start_node(env, 'plant_sim', [sc, f'record_path:={out}', 'wait_for_subscribers:=2',
                                          'duration:=0.0'])
    procs.append(plant)

    def tripped():
        return any(lv == DiagnosticStatus.ERROR and 'divergence' in msg
                   for lv, msg in _statuses(diags, 'plant_sim: motor command'))
    assert probe.spin_until(tripped, 120, [plant])
    # latched: still ERROR 1.5 s later, the plant applying 0 V all that time
    probe.reset_after_latched_trip(diags, 'plant_sim: motor command', 'plant_sim/reset')
    plant.send_signal(signal.SIGINT)
    plant.wait(30)
    rec = np.load(out)
    cmd = rec['command']
    # the sample of the trip, from the first ERROR report (its values carry the sample
    # count after the tripped one): from it on 0 V for as long as the trip was held
    first = next(st for arr in diags for st in arr.status
                 if st.name == 'plant_sim: motor command' and 'divergence' in st.message)
    k = int(dict((kv.key, kv.value) for kv in first.values)['sample']) - 1
    assert np.count_nonzero(cmd[:k]) > 10              # it was driving the arm ...
    assert np.all(cmd[k:k + 300] == 0.0)                # ... then 0 V, latched
    assert int(rec['divergence_trips']) >= 1
    assert np.all(np.isfinite(rec['theta_m']))


@pytest.mark.parametrize('lowpass', [0.0, 100.0])
def test_bad_messages_on_a_running_graph_are_held_counted_and_nothing_dies(env, probe, procs,
                                                                           lowpass):
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    from geometry_msgs.msg import WrenchStamped
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64
    diags = probe.collect(DiagnosticArray, '/diagnostics', field=None)
    applied = probe.collect(Float64, 'motor_command/applied')
    torque = probe.collect(WrenchStamped, 'coupling_torque', field='wrench')
    sc = f'scenario:={REALTIME}'
    # with the strain estimator's low-pass on, one NaN raw sample once poisoned its filter
    # state and every command after it (7084 of 7776 NaN, the live run)
    for node in ('strain_torque_estimator', 'payload_estimator', 'trajectory_server',
                 'adaptive_controller'):
        extra = [f'lowpass_cutoff:={lowpass}'] if node == 'strain_torque_estimator' else []
        procs.append(start_node(env, node, [sc, 'play_scenario:=true', *extra]))
    plant = start_node(env, 'plant_sim', [sc, 'mode:=realtime', 'duration:=0.0',
                                          'wait_for_subscribers:=2'])
    procs.append(plant)
    assert probe.spin_until(lambda: len(applied) >= 500, 90, [plant])
    js = probe.node.create_publisher(JointState, 'joint_states', 10)
    raw = probe.node.create_publisher(WrenchStamped, 'strain_gauge/raw', 10)
    ref = probe.node.create_publisher(JointState, 'reference', 10)
    # joint_states: controller and payload estimator (the strain estimator takes it only
    # for a tip listener, the trajectory server only to find its hold)
    assert probe.spin_until(lambda: js.get_subscription_count() >= 2 and
                            raw.get_subscription_count() >= 1, 30)
    bad = [JointState(name=['motor'], position=[]),
           JointState(name=['motor', 'x'], position=[0.1]),
           JointState(name=['motor'], position=[math.nan]),
           JointState(name=['motor'], position=[1e300])]
    w = WrenchStamped()
    w.wrench.torque.z = math.nan
    names = ('adaptive_controller: inputs', 'strain_torque_estimator: inputs',
             'payload_estimator: inputs')

    def warned():
        return all(any(lv == DiagnosticStatus.WARN for lv, _ in _statuses(diags, name))
                   for name in names)
    # the readers keep the newest 3 samples: a bad message among the plant's 500 Hz ones is
    # read only if the node takes it before it is superseded, so the batch goes out again
    # (every 0.2 s) until each node has read one and said so (WARN on /diagnostics)
    n0 = len(applied)
    deadline = time.monotonic() + 60
    while not warned() and time.monotonic() < deadline:
        for m in bad:
            js.publish(m)
            ref.publish(JointState(name=['motor'], position=[0.0]))      # no joint tip
        raw.publish(w)
        probe.spin_for(0.2)
    for name in names:
        levels = _statuses(diags, name)
        assert any(lv == DiagnosticStatus.WARN for lv, _ in levels), name
    assert probe.spin_until(lambda: len(applied) >= n0 + 500, 60, [plant])
    for p in procs:
        assert p.poll() is None, p.args                 # every node still runs
    assert all(math.isfinite(v) for v in applied)
    assert any(v != 0.0 for v in applied[n0:])           # and still controls
    assert len(torque) > 500 and all(math.isfinite(w.torque.z) for w in torque)


def test_a_started_or_restarted_trajectory_server_holds_until_a_goal_without_gaps(
        env, probe, procs):
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64, String
    sc = f'scenario:={REALTIME}'
    refs = probe.collect(JointState, 'reference', field=None)
    encoder = probe.collect(JointState, 'joint_states', field=None)
    status = probe.collect(String, 'reference/status')
    rt = 'realtime_priority:=40'
    for node in ('strain_torque_estimator', 'payload_estimator', 'adaptive_controller'):
        procs.append(start_node(env, node, [sc, rt]))
    server = start_node(env, 'trajectory_server', [sc, rt])    # play_scenario: false
    procs.append(server)
    plant = start_node(env, 'plant_sim', [sc, 'mode:=realtime', 'duration:=0.0',
                                          'wait_for_subscribers:=2', rt])
    procs.append(plant)
    assert probe.spin_until(lambda: len(refs) >= 1000, 90, [plant, server])
    # no goal: the reference holds where the arm was (the scenario would move it to 1 rad)
    assert max(abs(m.position[0]) for m in refs) < 1e-3
    goal = probe.node.create_publisher(Float64, 'goal', 10)
    assert probe.spin_until(lambda: goal.get_subscription_count() >= 1, 30)
    n0 = len(refs)
    sent = time.monotonic()
    goal.publish(Float64(data=0.5))
    assert probe.spin_until(lambda: bool(status), 60)
    print(f'first goal answered in {time.monotonic() - sent:.2f} s')
    assert status[-1].startswith('accepted')
    # a second goal while the arm moves: joined to the motion (or, if the sum would exceed
    # the command budget, started where the motion ends: the status says which)
    assert probe.spin_until(lambda: len(refs) >= n0 + 150, 30, [plant, server])
    goal.publish(Float64(data=0.2))
    assert probe.spin_until(lambda: len(status) >= 2, 60)
    assert status[-1].startswith('accepted: 0.5 -> 0.2 rad'), status
    # both moves done (how soon depends on the designs: the planner runs beside the graph)
    assert probe.spin_until(lambda: len(refs) >= n0 + 1500 and
                            abs(refs[-1].position[0] - 0.2) < 1e-9, 90, [plant, server])
    during = refs[n0:]
    k = [round(stamp_s(m.header.stamp) / 2e-3) for m in during]
    # planning off the sample path is the in-process test's to judge (ticks answered while
    # the planner designs, test_node_promises); here, on a loaded machine, what holds
    # whatever the timing: every reference answers a sample of the plant's clock (on the
    # 2 ms grid, each once, in order; the server keeps the newest tick, so a stall of its
    # process skips ticks rather than answering them late)
    t = np.array([stamp_s(m.header.stamp) for m in during])
    assert np.max(np.abs(t / 2e-3 - np.round(t / 2e-3))) < 1e-3
    assert np.all(np.diff(k) >= 1)
    print(f'largest gap between references {max(np.diff(k)) * 2e-3:.3f} s')
    pos = np.array([m.position[0] for m in during])
    vel = np.array([m.velocity[0] for m in during])
    steps = np.maximum(np.diff(k), 1)
    # smooth through both goals: no jump in angle or velocity at a join (a 0.5 rad move
    # in 1 s stays below 2 rad/s and 20 rad/s^2 on the carbon arm's budget)
    assert np.max(np.abs(np.diff(pos)) / steps) < 2.0 * 2e-3
    assert np.max(np.abs(np.diff(vel)) / steps) < 20.0 * 2e-3
    assert abs(during[-1].position[0] - 0.2) < 1e-9
    # a restarted server holds where the arm is: no replay of the scenario, no jump to 0
    server.send_signal(signal.SIGINT)
    server.wait(20)
    procs.remove(server)
    probe.spin_until(lambda: False, 0.5)          # its last messages in flight arrive
    n1, e1 = len(refs), len(encoder)
    again = start_node(env, 'trajectory_server', [sc, rt])
    procs.append(again)
    # the new server's references: stamped after the old one stopped (on a loaded machine
    # the old server's last ones may still arrive after n1: once, 384 of the first 500 did)
    assert probe.spin_until(lambda: len(encoder) > e1, 30, [plant])
    stopped = stamp_s(encoder[e1].header.stamp)

    def new_refs():
        return [m.position[0] for m in refs[n1:] if stamp_s(m.header.stamp) > stopped]
    assert probe.spin_until(lambda: len(new_refs()) > 400, 60, [plant, again])
    held = new_refs()
    assert max(held) - min(held) == 0.0                    # one position, held

    # ... where the arm is: an encoder angle the plant published once the old server had
    # stopped (the first the new server received; which one depends on when its
    # subscription matched; the arm drifts at 0 V while no server runs)
    assert held[0] in {m.position[0] for m in encoder[e1:]}


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_a_sigkilled_recorder_leaves_a_bag_that_reindex_makes_whole(env, probe, procs,
                                                                    tmp_path, storage):
    import json
    from rosbags.rosbag2 import Reader
    from std_msgs.msg import String
    from flexarm_ros.bag.reindex import reindex
    from flexarm_ros.common import LATCHED
    bag = tmp_path / 'bag'
    status = probe.collect(String, 'recorder/status', LATCHED)
    sc = f'scenario:={SCENARIO}'
    rec = start_node(env, 'recorder', [f'bag_path:={bag}', f'storage:={storage}', sc])
    procs.append(rec)
    for node in ('strain_torque_estimator', 'payload_estimator', 'trajectory_server',
                 'robust_controller'):
        procs.append(start_node(env, node, [sc, 'play_scenario:=true']))
    procs.append(start_node(env, 'plant_sim', [sc, 'mode:=realtime', 'duration:=0.0',
                                               'wait_for_subscribers:=3',
                                               'wait_for_command_subscribers:=2']))

    def written():
        return json.loads(status[-1]).get('/flexarm/joint_states', 0) if status else 0
    assert probe.spin_until(lambda: written() >= 2500, 120, [rec])      # 5 s of samples
    at_kill = json.loads(status[-1])
    rec.kill()
    rec.wait(10)
    assert not (bag / 'metadata.yaml').exists()          # what a SIGKILL leaves
    with pytest.raises(Exception):
        Reader(bag).open()
    report = reindex(bag)
    with Reader(bag) as reader:                           # a complete bag again
        counts = {c.topic: c.msgcount for c in reader.connections}
        sizes = {}
        for conn, _t, raw in reader.messages():
            sizes.setdefault(conn.topic, []).append(len(raw))
    assert counts == report['topics']
    # the loss: what the recorder had reported written but the file did not keep; its
    # bound is the writer's unflushed part (MCAP: one chunk of 1 MiB of records; sqlite3:
    # the half second between commits); the status is up to 0.5 s old, so this is at most
    # the true loss
    lost = {t: n - counts.get(t, 0) for t, n in at_kill.items()}
    lost_bytes = sum(max(n, 0) * (np.mean(sizes[t]) + 31) for t, n in lost.items() if t in sizes)
    seconds = at_kill['/flexarm/joint_states'] / 500.0
    per_second = sum(n * (np.mean(sizes[t]) + 31) for t, n in at_kill.items()
                     if t in sizes) / seconds
    bound = 2 ** 20 + 8192 if storage == 'mcap' else 0.5 * per_second
    assert lost_bytes <= bound, (lost, lost_bytes, bound)
    assert counts['/flexarm/joint_states'] >= 0.5 * at_kill['/flexarm/joint_states']
    assert any(p.name.endswith('.unindexed') for p in bag.iterdir())


def test_nodes_of_another_namespace_or_domain_cannot_command_the_arm(env, probe, procs):
    import subprocess
    import sys
    from sensor_msgs.msg import JointState
    from flexarm_ros.graph.domains import localhost_env, reserved_domain
    seen = probe.collect(JointState, 'joint_states', field=None)
    plant = start_node(env, 'plant_sim', [f'scenario:={SCENARIO}', 'mode:=realtime',
                                          'duration:=0.0', 'wait_for_subscribers:=0'])
    procs.append(plant)
    pub = [sys.executable, '-m', 'flexarm_ros.cli', 'topic', 'pub', '-r', '100']
    with reserved_domain() as other:
        procs.append(subprocess.Popen(pub + ['/flexarm/motor_command', 'std_msgs/msg/Float64',
                                             '{data: 1.5}'], env=localhost_env(other),
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        procs.append(subprocess.Popen(pub + ['/elsewhere/motor_command',
                                             'std_msgs/msg/Float64', '{data: 1.5}'], env=env,
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        # neither is a command publisher of this arm: the plant never starts, nothing moves
        probe.spin_until(lambda: False, 8.0)
        assert seen == [] and plant.poll() is None
        assert probe.node.count_publishers('/flexarm/motor_command') == 0
