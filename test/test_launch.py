"""Launch files (the ROS 2 launch YAML frontend) and the ``flexarm launch`` launcher."""

import os
from pathlib import Path
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from flexarm_core.control.base import load_plugins
from flexarm_core.errors import ConfigError
from flexarm_core.scenario import load_scenario
from flexarm_ros.graph.launch_file import load_launch
from flexarm_ros.graph.processes import popen

ROOT = Path(__file__).resolve().parent.parent
LAUNCH = [ROOT / 'launch' / n for n in ('sim.launch.yaml', 'rig.launch.yaml')]
CONTAINERS = [ROOT / 'launch' / n for n in ('sim_container.launch.yaml',
                                            'rig_container.launch.yaml')]
CONTROLLERS = tuple(sorted(load_plugins()))    # every registered kind
SCENARIO = ROOT / 'config' / 'scenarios' / 'robust_carbon.yaml'


def test_the_package_ships_the_sim_and_rig_launch_files():
    assert {p.name for p in LAUNCH} == {'sim.launch.yaml', 'rig.launch.yaml'}


@pytest.mark.parametrize('controller', CONTROLLERS)
@pytest.mark.parametrize('path', LAUNCH, ids=[p.name for p in LAUNCH])
def test_each_launch_file_resolves_to_installed_executables_for_each_controller(
        path, controller):
    from flexarm_ros.cli.ros import NODES
    plan = load_launch(path, {'controller': controller})
    exes = [n.executable for n in plan.nodes]
    # the generic controller executable, named and parametrised for the kind
    node = next(n for n in plan.nodes if n.executable == 'controller')
    assert node.name == f'{controller}_controller' and ('kind', controller) in node.params
    assert all(e in NODES and n.pkg == 'flexarm_ros' for e, n in zip(exes, plan.nodes))
    # the node that owns time ends the launch; every other node runs on its /clock
    owner = 'plant_sim' if path.name == 'sim.launch.yaml' else 'hardware_bridge'
    assert [n.executable for n in plan.nodes if n.shutdown_on_exit] == [owner]
    for n in plan.nodes:
        params = dict(n.params)
        assert n.namespace == '/flexarm'
        assert Path(params['scenario']).is_file()
        if n.executable != owner:
            assert params['use_sim_time'] is True
        for key, value in n.params:
            if key == 'file':
                assert Path(value).is_file()


def test_a_launch_file_outside_the_subset_is_refused_with_the_entry_named(tmp_path):
    bad = tmp_path / 'bad.launch.yaml'
    bad.write_text('launch:\n- node: {pkg: flexarm_ros, exec: plant_sim, respawn: true}\n')
    with pytest.raises(ConfigError, match=r'launch\[0\]\.node: unsupported key\(s\) respawn'):
        load_launch(bad)
    bad.write_text('launch:\n- group: {}\n')
    with pytest.raises(ConfigError, match="unsupported action 'group'"):
        load_launch(bad)
    bad.write_text('launch:\n- node: {pkg: flexarm_ros, exec: $(var nope)}\n')
    with pytest.raises(ConfigError, match="launch argument 'nope' is not declared"):
        load_launch(bad)
    with pytest.raises(ConfigError, match='unknown launch argument.*colour'):
        load_launch(LAUNCH[0], {'colour': 'red'})


def _launch_cmd(*args):
    return [sys.executable, '-m', 'flexarm_ros.cli', 'launch', *args]


def test_the_sim_launch_file_runs_the_lockstep_graph_on_sim_time_and_reproduces_simulate(
        tmp_path, ros_domain):
    from flexarm_ros.graph.domains import localhost_env
    out = tmp_path / 'run.npz'
    run = subprocess.run(_launch_cmd('flexarm_ros', 'sim.launch.yaml', 'mode:=lockstep',
                                     'duration:=3.0', f'record_path:={out}', 'play_scenario:=true',
                                     f'scenario:={SCENARIO}'),
                         env=localhost_env(ros_domain), capture_output=True, text=True,
                         timeout=300)
    assert run.returncode == 0, run.stderr[-3000:]
    rec = np.load(out)
    res, _ = load_scenario(SCENARIO).run()
    assert len(rec['t']) == len(res.t)
    np.testing.assert_allclose(rec['theta_t'], res.theta_t[0], rtol=0, atol=1e-9)
    # every node ended with the plant (on_exit: shutdown): the five of the loop and the
    # beam's visualizer
    assert run.stderr.count('process started with pid') == 6
    assert run.stderr.count('process has finished') == 6


def test_the_container_launch_runs_the_same_graph_in_one_process_and_reproduces_simulate(
        tmp_path, ros_domain):
    from flexarm_ros.graph.domains import localhost_env
    out = tmp_path / 'run.npz'
    run = subprocess.run(_launch_cmd('flexarm_ros', 'sim_container.launch.yaml',
                                     'mode:=lockstep', 'duration:=3.0', f'record_path:={out}',
                                     'play_scenario:=true', f'scenario:={SCENARIO}'),
                         env=localhost_env(ros_domain), capture_output=True, text=True,
                         timeout=300)
    assert run.returncode == 0, run.stderr[-3000:]
    rec = np.load(out)
    res, _ = load_scenario(SCENARIO).run()
    np.testing.assert_allclose(rec['theta_t'], res.theta_t[0], rtol=0, atol=1e-9)
    assert run.stderr.count('process started with pid') == 1          # one process
    assert '6 nodes of sim.launch.yaml in this process' in run.stderr


@pytest.mark.parametrize('path', CONTAINERS, ids=[p.name for p in CONTAINERS])
def test_each_container_launch_passes_its_arguments_to_the_graph_it_runs(path):
    plan = load_launch(path, {'controller': 'pid'})
    (node,) = [n for n in plan.nodes if n.executable == 'container']
    params = dict(node.params)
    inner = load_launch(params['launch_file'], dict(a.split(':=', 1)
                                                    for a in params['launch_arguments']))
    ctrl = next(n for n in inner.nodes if n.executable == 'controller')
    assert ('kind', 'pid') in ctrl.params and node.shutdown_on_exit


def _pids(log: Path, n: int, timeout: float = 60.0) -> list[int]:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        lines = [ln for ln in log.read_text().splitlines() if 'process started with pid' in ln]
        if len(lines) >= n:
            return [int(ln.rsplit('[', 1)[1].rstrip(']')) for ln in lines]
        time.sleep(0.1)
    raise AssertionError(f'the launcher did not start {n} processes: {log.read_text()}')


def _alive(pid: int) -> bool:
    try:
        with open(f'/proc/{pid}/stat') as fh:
            return fh.read().split(')')[-1].split()[0] != 'Z'
    except FileNotFoundError:
        return False


def _wait_gone(pids, timeout):
    end = time.monotonic() + timeout
    while time.monotonic() < end and any(_alive(p) for p in pids):
        time.sleep(0.1)
    return [p for p in pids if _alive(p)]


@pytest.mark.parametrize('sig', ['SIGINT', 'SIGTERM', 'SIGHUP', 'SIGKILL'])
def test_a_backgrounded_launcher_ends_every_node_on_a_signal(tmp_path, ros_domain, sig):
    # started with & from a non-interactive shell (SIGINT ignored, as a CI job or a script
    # does it); a realtime graph that would run for ever
    from flexarm_ros.graph.domains import localhost_env
    log = tmp_path / 'launch.log'
    cmd = ' '.join(_launch_cmd('flexarm_ros', 'sim.launch.yaml', f'scenario:={SCENARIO}'))
    shell = subprocess.run(['bash', '-c', f'{cmd} > {log} 2>&1 & echo $!'],
                           env=localhost_env(ros_domain), capture_output=True, text=True,
                           timeout=30, stdin=subprocess.DEVNULL)
    launcher = int(shell.stdout.strip())
    children = _pids(log, 5)
    try:
        time.sleep(2.0)                          # the nodes are up and spinning
        assert all(_alive(p) for p in [launcher, *children])
        os.kill(launcher, getattr(signal, sig))
        # SIGKILL leaves no launcher to escalate: the children's parent-death SIGTERM ends
        # them; otherwise the launcher's SIGINT (then SIGTERM after 5 s)
        assert _wait_gone([launcher, *children], 30) == []
    finally:
        for p in [launcher, *children]:
            if _alive(p):
                os.kill(p, signal.SIGKILL)
    if sig != 'SIGKILL':
        assert f'received {sig}' in log.read_text()


def test_the_rig_launch_file_closes_the_loop_through_the_bridge_on_the_emulated_rig(
        tmp_path, ros_domain, monkeypatch):
    from std_msgs.msg import Float64
    from rosprobe import isolated_env, nonzero_count, Probe
    env = isolated_env(monkeypatch, ros_domain)
    scenario = ROOT / 'config' / 'scenarios' / 'adaptive_carbon.yaml'
    port_file = tmp_path / 'port'
    emu = popen([sys.executable, '-m', 'flexarm_ros.cli', 'rig-emulator', str(scenario),
                 '--port-file', str(port_file)], env, 'rig-emulator')
    launch = None
    probe = Probe()
    try:
        end = time.monotonic() + 60
        while not port_file.exists() and time.monotonic() < end:
            time.sleep(0.05)
        applied = probe.collect(Float64, 'motor_command/applied')
        launch = popen(_launch_cmd('flexarm_ros', 'rig.launch.yaml',
                                   f'port:={port_file.read_text().strip()}',
                                   f'scenario:={scenario}'), env, 'launch')
        # the controller's commands reach the rig: the graph runs on the rig's /clock
        assert probe.spin_until(lambda: nonzero_count(applied) >= 200, 90, [emu, launch])
        launch.send_signal(signal.SIGINT)
        assert launch.wait(30) == 0
    finally:
        probe.close()
        for p in (launch, emu):
            if p is not None and p.poll() is None:
                p.send_signal(signal.SIGINT)
                try:
                    p.wait(20)
                except subprocess.TimeoutExpired:
                    p.kill()
