"""The graph on two hosts: network namespaces joined by a veth pair, DDS across, link cut.

Host ``a`` runs the plant (and a recorder of what the plant sees), host ``b`` the
estimators, the trajectory server, the controller and a recorder; DDS discovers across the
link as across two machines (UDPv4 only: no shared-memory shortcut between the
namespaces; the peer named in ``ROS_STATIC_PEERS`` so that discovery does not depend on
multicast routes).  Mid-run the link is cut (``ip link set ... down``) for 2 s and
restored.
"""

import os
from pathlib import Path
import shutil
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')
from flexarm_ros.graph.processes import popen, stop_all  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
LOOP = str(ROOT / 'config' / 'scenarios' / 'adaptive_carbon.yaml')
WATCHDOG = 0.05          # the plant's watchdog_timeout here (s)
NET = '10.231.0'


def _ip(*args: str) -> None:
    subprocess.run(['ip', *args], check=True, capture_output=True, timeout=30)


@pytest.fixture()
def hosts():
    """Two network namespaces ``<tag>a``, ``<tag>b`` joined by veth ``<tag>a0``-``<tag>b0``."""
    if shutil.which('ip') is None or os.geteuid() != 0:
        pytest.skip('needs root and iproute2 (ip netns)')
    tag = f'fa{os.getpid() % 100000}'
    a, b = tag + 'a', tag + 'b'
    try:
        _ip('netns', 'add', a)
        _ip('netns', 'add', b)
        _ip('link', 'add', a + '0', 'type', 'veth', 'peer', 'name', b + '0')
        for ns, addr in ((a, f'{NET}.1/24'), (b, f'{NET}.2/24')):
            _ip('link', 'set', ns + '0', 'netns', ns)
            _ip('-n', ns, 'addr', 'add', addr, 'dev', ns + '0')
            _ip('-n', ns, 'link', 'set', 'lo', 'up')
            _ip('-n', ns, 'link', 'set', ns + '0', 'up')
        yield a, b
    finally:
        for ns in (a, b):
            subprocess.run(['ip', 'netns', 'del', ns], capture_output=True, timeout=30)


def _host_env(domain: int, peer: str) -> dict:
    env = dict(os.environ)
    env.update({'ROS_DOMAIN_ID': str(domain), 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET',
                'ROS_STATIC_PEERS': peer, 'FASTDDS_BUILTIN_TRANSPORTS': 'UDPv4'})
    return env


def _run(ns: str, env: dict, node: str, *params: str) -> subprocess.Popen:
    cmd = ['ip', 'netns', 'exec', ns, sys.executable, '-m', 'flexarm_ros.cli', 'run', node,
           '--ros-args', '-r', '__ns:=/flexarm']
    for p in (*params, *(() if node == 'recorder' else ('realtime_priority:=40',))):
        cmd += ['-p', p]
    return popen(cmd, env, f'{ns}-{node}')


class _Watch:
    """``flexarm topic echo`` of the applied command on a host: (monotonic s, volts)."""

    def __init__(self, ns: str, env: dict) -> None:
        self.values: list[tuple[float, float]] = []
        self.proc = subprocess.Popen(
            ['ip', 'netns', 'exec', ns, sys.executable, '-m', 'flexarm_ros.cli', 'topic',
             'echo', '/flexarm/motor_command/applied', 'std_msgs/msg/Float64', '--field',
             'data', '--timeout', '0'], env=env, stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL, text=True)
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            try:
                self.values.append((time.monotonic(), float(line)))
            except ValueError:                 # the '---' separators
                continue

    def nonzero_since(self, t: float) -> int:
        return sum(1 for w, v in list(self.values) if w >= t and v != 0.0)


def _wait(cond, timeout: float, procs) -> bool:
    end = time.monotonic() + timeout
    while not cond() and time.monotonic() < end:
        if any(p.poll() is not None for p in procs):
            return False
        time.sleep(0.05)
    return cond()


def _bag(path: Path) -> dict:
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import get_typestore, Stores
    ts = get_typestore(Stores.ROS2_JAZZY)
    out: dict = {}
    with Reader(path) as reader:
        for conn, t, raw in reader.messages():
            out.setdefault(conn.topic, []).append((t, ts.deserialize_cdr(raw, conn.msgtype)))
    return out


def test_the_graph_across_two_hosts_fails_to_0_v_when_the_link_is_cut_and_recovers(
        hosts, ros_domain, tmp_path, monkeypatch):
    from flexarm_ros.graph import processes
    monkeypatch.setattr(processes, 'LOG_DIR', tmp_path / 'process-logs')
    a, b = hosts
    env_a, env_b = _host_env(ros_domain, f'{NET}.2'), _host_env(ros_domain, f'{NET}.1')
    sc = f'scenario:={LOOP}'
    record = tmp_path / 'plant.npz'
    procs = []
    watch = None
    try:
        procs.append(_run(a, env_a, 'recorder', f'bag_path:={tmp_path / "bag_a"}',
                          'topics:=[/diagnostics, motor_command/applied]'))
        for node in ('strain_torque_estimator', 'payload_estimator', 'adaptive_controller'):
            procs.append(_run(b, env_b, node, sc))
        procs.append(_run(b, env_b, 'trajectory_server', sc, 'play_scenario:=true'))
        procs.append(_run(b, env_b, 'recorder', f'bag_path:={tmp_path / "bag_b"}',
                          'topics:=[joint_states, reference, motor_command/stamped, '
                          '/diagnostics]'))
        watch = _Watch(a, env_a)
        plant = _run(a, env_a, 'plant_sim', sc, 'mode:=realtime', 'duration:=0.0',
                     f'watchdog_timeout:={WATCHDOG}', f'record_path:={record}',
                     'wait_for_subscribers:=3')
        procs.append(plant)
        # the loop closes across the link: the controller's commands reach the plant ...
        assert _wait(lambda: watch.nonzero_since(0.0) >= 1500, 120, procs)
        # ... then the link goes down for 2 s
        _ip('-n', a, 'link', 'set', a + '0', 'down')
        t_cut, cut_wall = time.monotonic(), time.time()          # after the cut took effect
        time.sleep(2.0)
        t_restore, restore_wall = time.monotonic(), time.time()  # before the link is back
        _ip('-n', a, 'link', 'set', a + '0', 'up')
        # recovery: commands from host b are applied again
        assert _wait(lambda: watch.nonzero_since(t_restore) >= 2500, 90, procs)
        stop_wall = time.time()
    finally:
        if watch is not None:
            watch.proc.send_signal(signal.SIGINT)
            procs.append(watch.proc)
        stop_all(procs, timeout=20)
    rec = np.load(record)
    wall, volts = rec['wall'], rec['command']
    print('ages after the restore:', dict(zip(*[x.tolist() for x in np.unique(
        rec['age'][wall > t_restore + 1.0], return_counts=True)])))
    # 0 V within the watchdog time: every sample published later than WATCHDOG after the
    # cut and before the link was back got 0 V (no command can cross a link that is down)
    cut = (wall > t_cut + WATCHDOG) & (wall < t_restore)
    assert np.count_nonzero(cut) > 0.8 * (2.0 - WATCHDOG) / 2e-3
    assert np.all(volts[cut] == 0.0)
    # no command could cross: the last one grew older than max_command_age (held that long,
    # then 0 V, counted stale)
    assert int(rec['commands_stale']) + int(rec['commands_missing']) >= 1
    assert rec['age'].max() <= int(rec['max_command_age'])
    # recovery: controlled again after the link is back, and the arm on its reference
    after = wall > t_restore + 1.0
    assert np.count_nonzero(volts[after]) > 0.9 * np.count_nonzero(after)
    assert abs(rec['theta_t'][-1] - 1.0) < 0.05          # the scenario's 1 rad
    # the fault diagnosed on host a while the link was down, cleared after
    diags = [(t * 1e-9, st) for t, arr in _bag(tmp_path / 'bag_a')['/diagnostics']
             for st in arr.status if st.name == 'plant_sim: motor command']
    assert any(st.level != 0 and 'without a fresh command' in st.message for t, st in diags
               if cut_wall <= t <= restore_wall + 1.0)
    assert any(st.level == 0 for t, st in diags if restore_wall + 1.0 < t < stop_wall)
    # host b recorded nothing out of order: the encoder samples it got, in sample order
    bag_b = _bag(tmp_path / 'bag_b')
    stamps = [m.header.stamp.sec + m.header.stamp.nanosec * 1e-9
              for _, m in bag_b['/flexarm/joint_states']]
    assert len(stamps) > 3000 and np.all(np.diff(stamps) > 0)
    ref = [m.header.stamp.sec + m.header.stamp.nanosec * 1e-9
           for _, m in bag_b['/flexarm/reference']]
    assert np.all(np.diff(ref) > 0)
