"""The package as a ROS user builds it.

The package as a ROS user builds it: colcon into a scratch workspace, then the installed
executables (what ``ros2 run`` starts) with the workspace's ``install/setup.bash`` sourced
and the source tree out of the import path.
"""

import json
import os
from pathlib import Path
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest

from flexarm_core.scenario import load_scenario
from flexarm_ros.graph.processes import stop_all

ROOT = Path(__file__).resolve().parent.parent
COLCON = Path(sys.executable).with_name('colcon')
pytestmark = pytest.mark.workspace
NODES = ('strain_torque_estimator', 'payload_estimator', 'trajectory_server',
         'robust_controller', 'plant_sim')


def _source_copy(dest: Path) -> None:
    """The package's files as a fresh clone has them (tracked and new, not ignored)."""
    files = subprocess.run(['git', 'ls-files', '-z', '--cached', '--others',
                            '--exclude-standard'], cwd=ROOT, capture_output=True,
                           check=True).stdout.decode().split('\0')
    for f in filter(None, files):
        src = ROOT / f
        if src.is_file():
            (dest / f).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / f)


def _colcon(ws: Path, *args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    env = dict(os.environ, PATH=f'{COLCON.parent}:{os.environ["PATH"]}')
    for key in ('AMENT_PREFIX_PATH', 'COLCON_PREFIX_PATH', 'PYTHONPATH'):
        env.pop(key, None)
    return subprocess.run([str(COLCON), *args], cwd=ws, env=env, capture_output=True,
                          text=True, timeout=timeout, stdin=subprocess.DEVNULL)


def _sourced_env(ws: Path) -> dict[str, str]:
    """The environment after ``source install/setup.bash`` (what a ROS user's shell has)."""
    base = {k: v for k, v in os.environ.items()
            if k not in ('AMENT_PREFIX_PATH', 'COLCON_PREFIX_PATH', 'PYTHONPATH')}
    out = subprocess.run(['bash', '-c', f'source {ws}/install/setup.bash && env -0'],
                         env=base, capture_output=True, check=True).stdout.decode()
    return dict(line.split('=', 1) for line in out.split('\0') if '=' in line)


@pytest.fixture(scope='module')
def workspace(tmp_path_factory):
    ws = tmp_path_factory.mktemp('ws')
    _source_copy(ws / 'src' / 'flexarm_ros')
    res = _colcon(ws, 'build')
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    return ws


def test_colcon_build_installs_the_executables_where_ros2_run_finds_them(workspace):
    lib = workspace / 'install' / 'flexarm_ros' / 'lib' / 'flexarm_ros'
    from flexarm_ros.cli.ros import NODES as ALL
    for exe in (*ALL, 'flexarm'):
        assert os.access(lib / exe, os.X_OK), exe
    share = workspace / 'install' / 'flexarm_ros' / 'share'
    assert (share / 'ament_index' / 'resource_index' / 'packages' / 'flexarm_ros').is_file()
    for sub in ('package.xml', 'launch/sim.launch.yaml', 'launch/rig.launch.yaml',
                'config/platforms/carbon_fibre.yaml', 'config/params/plant_sim.yaml'):
        assert (share / 'flexarm_ros' / sub).is_file(), sub


def test_the_installed_package_finds_its_data_through_the_ament_index(workspace, tmp_path):
    env = _sourced_env(workspace)
    code = ('import json, flexarm_core; from flexarm_core.paths import share_dir; '
            'from flexarm_core.platforms import load_platform; '
            'print(json.dumps([flexarm_core.__file__, str(share_dir()), '
            'load_platform("carbon_fibre").name]))')
    out = subprocess.run([sys.executable, '-c', code], env=env, cwd=tmp_path,
                         capture_output=True, text=True, check=True)
    module, share, platform = json.loads(out.stdout)
    install = str(workspace / 'install' / 'flexarm_ros')
    assert module.startswith(install)          # not the source tree
    assert share == str(Path(install) / 'share' / 'flexarm_ros')
    assert platform == 'carbon_fibre'


def test_the_installed_executables_run_the_lockstep_graph_and_reproduce_simulate(
        workspace, tmp_path, ros_domain):
    from flexarm_ros.graph.domains import localhost_env
    env = localhost_env(ros_domain, _sourced_env(workspace))
    lib = workspace / 'install' / 'flexarm_ros' / 'lib' / 'flexarm_ros'
    share = workspace / 'install' / 'flexarm_ros' / 'share' / 'flexarm_ros'
    scenario = share / 'config' / 'scenarios' / 'robust_carbon.yaml'
    out = tmp_path / 'run.npz'
    procs = []
    try:
        for node in NODES:
            args = ['--ros-args', '-r', '__ns:=/flexarm', '-p', f'scenario:={scenario}']
            if node == 'plant_sim':
                args += ['-p', f'record_path:={out}', '-p', 'wait_for_subscribers:=2']
            else:
                args += ['-p', 'use_sim_time:=true', '-p', 'play_scenario:=true']
            procs.append(subprocess.Popen([str(lib / node), *args], env=env, cwd=tmp_path,
                                          stdout=subprocess.DEVNULL,
                                          stderr=subprocess.DEVNULL))
        assert procs[-1].wait(240) == 0
    finally:
        stop_all(procs)
    rec = np.load(out)
    res, _ = load_scenario(str(ROOT / 'config' / 'scenarios' / 'robust_carbon.yaml')).run()
    assert len(rec['t']) == len(res.t)
    np.testing.assert_allclose(rec['theta_t'], res.theta_t[0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(rec['command'], res.command[0], rtol=0, atol=1e-9)


def test_the_installed_launcher_starts_the_installed_executables(workspace, tmp_path,
                                                                 ros_domain):
    from flexarm_ros.graph.domains import localhost_env
    env = localhost_env(ros_domain, _sourced_env(workspace))
    lib = workspace / 'install' / 'flexarm_ros' / 'lib' / 'flexarm_ros'
    out = tmp_path / 'run.npz'
    run = subprocess.run([str(lib / 'flexarm'), 'launch', 'flexarm_ros', 'sim.launch.yaml',
                          'mode:=lockstep', 'duration:=0.5', f'record_path:={out}',
                          'play_scenario:=true'],
                         env=env, cwd=tmp_path, capture_output=True, text=True, timeout=240)
    assert run.returncode == 0, run.stderr[-3000:]
    assert len(np.load(out)['t']) == 251
    # ros2 launch's rule: the executable from the ament index, lib/<package>/<exec>
    code = ('from flexarm_ros.cli.ros import executable_command; '
            'print(executable_command("flexarm_ros", "plant_sim")[0])')
    found = subprocess.run([sys.executable, '-c', code], env=env, cwd=tmp_path,
                           capture_output=True, text=True, check=True).stdout.strip()
    assert found == str(lib / 'plant_sim')


def test_a_value_edited_in_the_installed_params_file_takes_effect_under_the_launch(
        workspace, tmp_path, ros_domain):
    from flexarm_ros.graph.domains import localhost_env
    env = localhost_env(ros_domain, _sourced_env(workspace))
    share = workspace / 'install' / 'flexarm_ros' / 'share' / 'flexarm_ros'
    params = share / 'config' / 'params' / 'trajectory_server.yaml'
    text = params.read_text()
    assert '    t_f: 1.0 ' in text
    params.write_text(text.replace('    t_f: 1.0 ', '    t_f: 2.5 '))
    plant = share / 'config' / 'params' / 'plant_sim.yaml'
    plant_text = plant.read_text()
    plant.write_text(plant_text.replace('    watchdog_timeout:', '    mode: lockstep\n'
                                        '    watchdog_timeout:'))
    lib = workspace / 'install' / 'flexarm_ros' / 'lib' / 'flexarm_ros'
    launch = subprocess.Popen([str(lib / 'flexarm'), 'launch', 'flexarm_ros', 'sim.launch.yaml',
                               'realtime_priority:=0'], env=env, cwd=tmp_path,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        def get(node, name):
            return subprocess.run([str(lib / 'flexarm'), 'param', 'get', node, name,
                                   '--timeout', '60'], env=env, capture_output=True,
                                  text=True, timeout=120)
        got = get('/flexarm/trajectory_server', 't_f')
        assert got.stdout.strip() == 'Double value is: 2.5', got.stderr
        # ... and the launch's own arguments come after the file: they win (mode:=realtime
        # is the launch's default, lockstep the edited file's)
        got = get('/flexarm/plant_sim', 'mode')
        assert got.stdout.strip() == 'String value is: realtime', got.stderr
    finally:
        stop_all([launch])
        params.write_text(text)
        plant.write_text(plant_text)


def test_colcon_build_with_symlink_install_reads_the_source_data(tmp_path):
    ws = tmp_path / 'ws'
    _source_copy(ws / 'src' / 'flexarm_ros')
    res = _colcon(ws, 'build', '--symlink-install')
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    share = ws / 'install' / 'flexarm_ros' / 'share' / 'flexarm_ros'
    target = (share / 'config' / 'platforms' / 'carbon_fibre.yaml').resolve()
    assert target == (ws / 'src' / 'flexarm_ros' / 'config' / 'platforms' /
                      'carbon_fibre.yaml').resolve()
    lib = ws / 'install' / 'flexarm_ros' / 'lib' / 'flexarm_ros'
    env = _sourced_env(ws)
    out = subprocess.run([str(lib / 'flexarm'), 'simulate', '--json', '--set',
                          'duration=0.2'], env=env, cwd=tmp_path, capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)['scenario'] == 'default'


# colcon test runs the package's pytest suite as ament_python does; the outer suite has run
# every module already, so this leg runs the lint tests (the ament template's) and one core
# module: what it proves is colcon's part (the build tree's tests found and run, the JUnit
# report written, colcon test-result reading it), not the modules a second time
COLCON_MODULES = ('test/test_flake8.py', 'test/test_pep257.py', 'test/test_platforms.py')


def test_colcon_test_runs_the_suite_and_colcon_test_result_reports_it(workspace):
    collected = subprocess.run([sys.executable, '-m', 'pytest', '--collect-only', '-q',
                                '-p', 'no:cacheprovider', *COLCON_MODULES], cwd=ROOT,
                               capture_output=True, text=True, check=True).stdout
    want = int(re.search(r'^(\d+) tests? collected', collected, re.M).group(1))
    # colcon takes arguments that look like its own options with a leading space
    res = _colcon(workspace, 'test', '--event-handlers', 'console_direct-',
                  '--pytest-args', *COLCON_MODULES, '-p', 'no:cacheprovider', timeout=1200)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    summary = _colcon(workspace, 'test-result', '--all', '--verbose')
    assert summary.returncode == 0, summary.stdout[-3000:]
    line = [ln for ln in summary.stdout.splitlines() if ln.startswith('Summary:')][-1]
    tests, errors, failures = (int(line.split()[i]) for i in (1, 3, 5))
    assert tests == want and errors == 0 and failures == 0, (line, want)
