"""Recording and analysis: real rosbag2 bags written by the recorder node, read back."""

import json
from pathlib import Path
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

pytest.importorskip('rclpy')
from rosbags.rosbag2 import Reader  # noqa: E402

from flexarm_core.metrics import to_jsonable  # noqa: E402
from flexarm_core.scenario import load_scenario  # noqa: E402
from flexarm_ros.cli import main  # noqa: E402
from flexarm_ros.graph.launch_file import launch_text  # noqa: E402
from flexarm_ros.graph.processes import popen, start_node, stop_all  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = str(ROOT / 'config' / 'scenarios' / 'robust_carbon.yaml')


def _start(env, node, *params):
    return start_node(env, node, params)


def _wait_recorded(probe, n, proc, timeout=60):
    """Until the recorder's ~/status counts n messages of joint_states (all in the bag)."""
    from std_msgs.msg import String
    from flexarm_ros.common import LATCHED
    status = probe.collect(String, 'recorder/status', LATCHED)

    def done():
        return bool(status) and json.loads(status[-1]).get('/flexarm/joint_states', 0) >= n
    assert probe.spin_until(done, timeout, [proc]), status[-1:]


def _recorded_run(env, bag, storage='mcap', stop_recorder=None, plant_extra=(), subscribers=4,
                  probe=None, via_cli=False):
    sc = f'scenario:={SCENARIO}'
    if via_cli:                          # the README's `flexarm bag record -o BAG`
        procs = [popen([sys.executable, '-m', 'flexarm_ros.cli', 'bag', 'record', '-o',
                        str(bag), '--storage', storage], env, 'bag-record')]
    else:
        procs = [_start(env, 'recorder', f'bag_path:={bag}', f'storage:={storage}', sc)]
    time.sleep(1.0)
    procs += [_start(env, n, sc, 'play_scenario:=true')
              for n in ('strain_torque_estimator', 'payload_estimator', 'trajectory_server',
                        'robust_controller')]
    plant = _start(env, 'plant_sim', sc, f'wait_for_subscribers:={subscribers}',
                   'wait_for_command_subscribers:=2', f'record_path:={bag}.npz', *plant_extra)
    try:
        if stop_recorder is not None:
            stop_recorder(plant)                 # returns when the recorder should stop
            procs[0].send_signal(signal.SIGTERM)
            procs[0].wait(20)
        plant.wait(120)
        if probe is not None and stop_recorder is None:
            _wait_recorded(probe, len(np.load(f'{bag}.npz')['t']), procs[0])
    finally:
        stop_all(procs + [plant])
    return bag


def _assert_every_sample_recorded(bag, n, extra):
    """Every topic of the run has its n samples in the bag (+ the plant's repeats of 0)."""
    with Reader(bag) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    for topic in ('joint_states', 'strain_gauge/raw', 'ground_truth/joint_states',
                  'coupling_torque', 'tip/joint_states', 'reference', 'motor_command/stamped',
                  'motor_command/applied', '/clock'):
        name = topic if topic.startswith('/') else f'/flexarm/{topic}'
        assert n <= counts[name] <= n + extra, topic


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_every_published_message_reaches_the_bag_and_metrics_match(
        env, probe, tmp_path, storage):
    bag = _recorded_run(env, tmp_path / 'bag', storage, probe=probe)
    res, sim = load_scenario(SCENARIO).run()
    n = len(res.t)
    # sample 0 is published again when a node was not matched in time (the plant counts it)
    _assert_every_sample_recorded(bag, n, int(np.load(f'{bag}.npz')['start_retries']))
    from flexarm_ros.cli.bag import analyze
    metrics, _ = analyze(bag)
    for key, value in to_jsonable(sim).items():
        if value is None:
            assert metrics[key] is None
        else:
            assert metrics[key] == pytest.approx(value, rel=1e-9, abs=1e-12), key


@pytest.mark.parametrize('intra', [True, False], ids=['intra-process', 'dds'])
def test_a_single_process_graph_reproduces_simulate_and_reaches_an_outside_recorder(
        env, probe, tmp_path, intra):
    # the five nodes in one process (messages between them handed over directly, or all
    # through DDS), a recorder in another process: it gets every message of the run
    bag = tmp_path / 'bag'
    sc = {'scenario': SCENARIO}
    nodes = [{'exec': n, 'params': {**sc, 'play_scenario': True}} for n in
             ('strain_torque_estimator', 'payload_estimator', 'trajectory_server',
              'robust_controller')]
    nodes.append({'exec': 'plant_sim', 'shutdown': True, 'params': {
        **sc, 'wait_for_subscribers': 4, 'wait_for_command_subscribers': 2,
        'record_path': f'{bag}.npz'}})
    desc = tmp_path / 'graph.launch.yaml'
    desc.write_text(launch_text(nodes))
    rec = _start(env, 'recorder', f'bag_path:={bag}', f'scenario:={SCENARIO}')
    cmd = [sys.executable, '-m', 'flexarm_ros.cli', 'launch', str(desc), '--single-process']
    if not intra:
        cmd.append('--no-intra-process')
    try:
        time.sleep(1.0)
        run = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=180)
        assert run.returncode == 0, run.stderr[-2000:]
        # the recorder lags behind a run this fast (~8e4 messages/s): until it has them all
        _wait_recorded(probe, len(np.load(f'{bag}.npz')['t']), rec)
    finally:
        stop_all([rec])
    res, sim = load_scenario(SCENARIO).run()
    out = np.load(f'{bag}.npz')
    np.testing.assert_allclose(out['theta_t'], res.theta_t[0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(out['command'], res.command[0], rtol=0, atol=1e-9)
    assert int(out['guard_watchdog']) == 0
    _assert_every_sample_recorded(bag, len(res.t), int(out['start_retries']))


def test_sigterm_mid_run_leaves_a_readable_bag(env, probe, tmp_path):
    # realtime for 12 s, the recorder is stopped by SIGTERM once 2 s of it have run
    from sensor_msgs.msg import JointState
    seen = probe.collect(JointState, 'joint_states', field=None)

    def two_seconds_in(plant):
        assert probe.spin_until(lambda: len(seen) >= 1000, 60, [plant])
    bag = _recorded_run(env, tmp_path / 'bag', stop_recorder=two_seconds_in,
                        plant_extra=('mode:=realtime', 'duration:=12.0'), subscribers=5)
    with Reader(bag) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        n = sum(1 for _ in reader.messages())
    assert n == sum(counts.values()) > 0
    assert 0 < counts['/flexarm/joint_states'] < 12.0 / 0.002


def test_analyze_names_a_missing_topic_and_refuses_a_corrupt_file(env, probe, tmp_path,
                                                                  capsys):
    bag = tmp_path / 'partial'
    proc = _start(env, 'recorder', f'bag_path:={bag}', 'topics:=[joint_states]')
    # the recorder is up and spinning (it reported on ~/status), then it is interrupted
    from std_msgs.msg import String
    from flexarm_ros.common import LATCHED
    status = probe.collect(String, 'recorder/status', LATCHED)
    assert probe.spin_until(lambda: bool(status), 60, [proc])
    proc.send_signal(signal.SIGINT)
    proc.wait(20)
    assert main(['analyze', str(bag), '--json']) == 0
    cap = capsys.readouterr()
    assert 'ground_truth/joint_states missing' in cap.err
    assert json.loads(cap.out)['missing_topics']
    bad = tmp_path / 'corrupt'
    bad.mkdir()
    (bad / 'metadata.yaml').write_text('rosbag2_bagfile_information: [garbage')
    assert main(['analyze', str(bad)]) == 2
    assert 'not a readable' in capsys.readouterr().err


def test_bag_info_lists_counts_and_rates(env, probe, tmp_path, capsys):
    bag = _recorded_run(env, tmp_path / 'bag', probe=probe)
    assert main(['bag', 'info', str(bag), '--json']) == 0
    info = json.loads(capsys.readouterr().out)
    js = [t for t in info['topics'] if t['topic'] == '/flexarm/joint_states'][0]
    # 3 s at 2 ms: 1501 samples, and each copy of sample 0 the plant resent at the start
    resent = int(np.load(f'{bag}.npz')['start_retries'])
    assert js['count'] == 1501 + resent
    # bag info's rate is over the bag's wall-time span (recorder receive times): the graph
    # runs lockstep, so only its sign is a property of the run
    assert js['rate_hz'] > 0


def test_flexarm_demo_writes_its_files_and_shows_vibration_suppressed(env, tmp_path):
    import re
    out = tmp_path / 'demo'
    res = subprocess.run([sys.executable, '-m', 'flexarm_ros.cli', 'demo', '--out', str(out),
                          '--domain', env['ROS_DOMAIN_ID']], env=env, capture_output=True,
                         text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-2000:]
    text = (out / 'metrics.json').read_text()
    report = json.loads(text)
    assert set(report) == {'part1_open_loop', 'part2_wave'}
    assert report['part2_wave']['payload_estimate'] == pytest.approx(0.15023, rel=0.25)
    for name, part in report.items():
        # measured on the graph's own run (the plant's record): under 1 % of the 1 rad move
        # 1 s after the reference ends, and a command whose noise above 20 Hz is under 10 %
        # of its peak; the study said so beforehand, and the report says which and why
        assert part['residual_after_1s'] < 0.01, name
        assert part['command_noise'] < 0.1 * part['peak_voltage'], name
        assert part['why']['suppresses_vibration'] and part['why']['study_controller'] in \
            part['why']['text']
        assert part['why']['text'] in res.stdout
    assert len(list(out.glob('*.png'))) >= 3
    assert (out / 'part1_open_loop_bag' / 'metadata.yaml').exists()
    # the bags show the beam: beam_visualizer's markers recorded at its 30 Hz of the run's
    # time (Foxglove draws them; ros2 bag play feeds RViz)
    with Reader(out / 'part2_wave_bag') as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        types = {c.topic: c.msgtype for c in reader.connections}
    assert types['/flexarm/beam/markers'] == 'visualization_msgs/msg/MarkerArray'
    end = float(np.load(out / 'part2_wave.npz')['t'][-1])
    assert counts['/flexarm/beam/markers'] >= 0.9 * end * 30
    # the animation: the two panels side by side, every frame of the run at 20 frames/s
    # (the shorter run's end: the plant's record of part 2), under 2 MB
    from PIL import Image
    gif = out / 'beam.gif'
    assert gif.stat().st_size < 2 * 2 ** 20
    end = float(np.load(out / 'part2_wave.npz')['t'][-1])
    with Image.open(gif) as im:
        assert im.n_frames == int(np.floor(end * 20 + 1e-9)) + 1
        assert im.size[0] > 1.8 * im.size[1]             # two square panels in a row
    # numbers as a reader wants them: no float reprs like 0.8720000000000001 (16 significant
    # digits), at most the 6 the report keeps

    def significant(number):
        return len(number.replace('.', '').lstrip('-0'))
    for where in (res.stdout, text):
        numbers = re.findall(r'-?\d+\.\d+', where)
        assert numbers and max(significant(x) for x in numbers) <= 6, \
            max(numbers, key=significant)


def test_the_demo_options_set_the_payloads_and_the_controllers(env, tmp_path):
    # --payload / --new-payload reach the plant: the payload estimator of each part finds
    # them (within 25 %, its accuracy on these runs as in the test above); --controller pid
    # runs part 2 with the fixed nominal PD of Table 5.6 (designed for 60.82 g, Mp = 0), which
    # overshoots at 200 g (the thesis: "reaching the 14 %", p. 134; the adaptive one does not)
    # and which the report says does not suppress the vibration there
    out = tmp_path / 'demo'
    res = subprocess.run([sys.executable, '-m', 'flexarm_ros.cli', 'demo', '--out', str(out),
                          '--payload', '0.09982', '--new-payload', '0.19992',
                          '--first-controller', 'lqr', '--controller', 'pid',
                          '--domain', env['ROS_DOMAIN_ID']], env=env,
                         capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-2000:]
    assert 'pid_controller' in res.stdout and 'lqr_controller' in res.stdout
    report = json.loads((out / 'metrics.json').read_text())
    assert set(report) == {'part1_lqr', 'part2_pid'}
    assert report['part1_lqr']['payload_estimate'] == pytest.approx(0.09982, rel=0.25)
    assert report['part2_pid']['payload_estimate'] == pytest.approx(0.19992, rel=0.25)
    assert report['part2_pid']['overshoot'] > 0.10
    assert not report['part2_pid']['why']['suppresses_vibration']
    assert report['part2_pid']['residual_after_1s'] > 0.01


def test_flexarm_bag_record_writes_zstd_mcap_that_analyze_plots(env, probe, tmp_path, capsys):
    bag = _recorded_run(env, tmp_path / 'bag', probe=probe, via_cli=True)
    n = len(np.load(f'{bag}.npz')['t'])
    with Reader(bag) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert n <= counts['/flexarm/joint_states'] <= n + 20
    # the recorder's default compression: zstd chunks (MCAP names each chunk's compression)
    data = b''.join(f.read_bytes() for f in bag.glob('*.mcap'))
    assert b'zstd' in data
    plots = tmp_path / 'plots'
    assert main(['analyze', str(bag), '--platform', 'carbon_fibre', '--plot', str(plots),
                 '--json']) == 0
    metrics = json.loads(capsys.readouterr().out)
    assert metrics['settling_time'] is not None
    pngs = sorted(plots.glob('*.png'))
    assert pngs and all(p.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n' for p in pngs)
