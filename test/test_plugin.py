"""docs/controllers.md's worked example, installed as a package of its own and run.

The example's two files are taken from the page as written, installed with pip into a
scratch directory (never into flexarm's tree or environment), and put on the path of the
processes run here: ``flexarm simulate``, ``flexarm deadline``, the node graph (the generic
``controller`` node, ``kind:=tip_damper``) and the comparison study.
"""

import json
import os
from pathlib import Path
import re
import subprocess
import sys

import numpy as np
import pytest

from flexarm_ros.graph.processes import start_node, stop_all

ROOT = Path(__file__).resolve().parent.parent
CONTROLLER = {'type': 'tip_damper', 'a': 0.02, 'kd': 0.05, 'tau': 0.04,
              'compensate_coupling': True, 'km': 'thesis'}


@pytest.fixture(scope='module')
def plugin(tmp_path_factory):
    """The example installed: the directory to put on PYTHONPATH."""
    page = (ROOT / 'docs' / 'controllers.md').read_text()
    files = re.findall(r'<!-- example: (\S+) -->\n```\w+\n(.*?)```\n<!-- /example -->', page,
                       re.S)
    assert {name for name, _ in files} == {'flexarm_tip_damper/__init__.py', 'pyproject.toml'}
    base = tmp_path_factory.mktemp('plugin')
    src = base / 'flexarm_tip_damper_pkg'
    for name, text in files:
        (src / name).parent.mkdir(parents=True, exist_ok=True)
        (src / name).write_text(text)
    site = base / 'site'
    # pip builds it as any user's package is built (an isolated build environment with
    # the setuptools its pyproject.toml asks for)
    res = subprocess.run([sys.executable, '-m', 'pip', 'install', '-q', '--no-deps',
                          '--disable-pip-version-check', '--target', str(site), str(src)],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    return site


def _env(site, base=None):
    env = dict(base or os.environ)
    env['PYTHONPATH'] = f'{site}{os.pathsep}{env.get("PYTHONPATH", "")}'.rstrip(os.pathsep)
    return env


def _simulate(site, controller, *extra):
    res = subprocess.run([sys.executable, '-m', 'flexarm_ros.cli', 'simulate', 'robust_carbon',
                          '--json', '--set', f'controller={json.dumps(controller)}', *extra],
                         env=_env(site), capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    return json.loads(res.stdout)


def test_the_example_runs_in_simulate_and_damps_the_motor_pds_ringing(plugin):
    mine = _simulate(plugin, CONTROLLER)
    plain = _simulate(plugin, {'type': 'motor_pd', 'a': 0.02, 'compensate_coupling': True,
                               'km': 'thesis'})
    assert mine['controller'] == 'tip_damper'
    assert mine['residual_vibration'] < 0.6 * plain['residual_vibration']


def test_the_example_is_a_kind_of_the_registry_and_refuses_a_bad_gain_by_its_key(plugin):
    code = ('from flexarm_core.control.base import load_plugins; '
            'print(load_plugins()["tip_damper"].__module__)')
    out = subprocess.run([sys.executable, '-c', code], env=_env(plugin), capture_output=True,
                         text=True, check=True).stdout
    assert out.strip() == 'flexarm_tip_damper'
    bad = subprocess.run([sys.executable, '-m', 'flexarm_ros.cli', 'simulate', 'robust_carbon',
                          '--set', f'controller={json.dumps(dict(CONTROLLER, kd=-1.0))}'],
                         env=_env(plugin), capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2 and 'controller.kd: must be >= 0 s, got -1.0' in bad.stderr


def test_the_example_runs_in_the_comparison_study(plugin):
    code = ('import json; from flexarm_core.study.peers import run_study, study_controllers; '
            'c = study_controllers(); r = run_study({"tip_damper": c["tip_damper"]}, '
            'payloads=(0.06082,), seeds=1); '
            'print(json.dumps([r.families["tip_damper"], '
            'r.at("tip_damper", "residual_after_1s", 0.06082)]))')
    out = subprocess.run([sys.executable, '-c', code], env=_env(plugin), capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    family, residual = json.loads(out.stdout)
    assert family == 'plugin' and np.isfinite(residual)


def test_the_example_runs_in_the_graph_under_the_realtime_contract(plugin, env, tmp_path,
                                                                   monkeypatch):
    # the generic controller node, kind:=tip_damper, in the lockstep graph: it publishes
    # its deadline, answers every sample with a command stamped with it, and the graph
    # reproduces flexarm simulate of the same scenario
    import yaml
    from flexarm_core.scenario import load_scenario
    data = yaml.safe_load((ROOT / 'config' / 'scenarios' / 'robust_carbon.yaml').read_text())
    data['controller'] = CONTROLLER
    data['name'] = 'tip_damper_carbon'
    scenario = tmp_path / 'tip_damper_carbon.yaml'
    scenario.write_text(yaml.safe_dump(data))
    record = tmp_path / 'run.npz'
    genv = _env(plugin, env)
    sc = f'scenario:={scenario}'
    procs = [start_node(genv, 'strain_torque_estimator', [sc]),
             start_node(genv, 'trajectory_server', [sc, 'play_scenario:=true']),
             start_node(genv, 'controller', [sc, 'kind:=tip_damper'])]
    plant = start_node(genv, 'plant_sim',
                       [sc, f'record_path:={record}', 'wait_for_subscribers:=1'])
    try:
        assert plant.wait(240) == 0
    finally:
        stop_all(procs + [plant])
    rec = np.load(record)
    monkeypatch.syspath_prepend(str(plugin))
    from flexarm_core.control.base import CONTROLLERS, load_plugins
    monkeypatch.setattr('flexarm_core.control.base._plugins_loaded', False)
    try:
        load_plugins(force=True)
        res, _ = load_scenario(str(scenario)).run()
        from flexarm_core.deadline import delay_margin
        tolerated = delay_margin(load_scenario(str(scenario)), d_max=20).samples
    finally:
        CONTROLLERS.pop('tip_damper', None)
    assert len(rec['t']) == len(res.t)
    np.testing.assert_allclose(rec['theta_t'], res.theta_t[0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(rec['command'], res.command[0], rtol=0, atol=1e-9)
    # every sample driven by its own stamped answer; the age limit within the deadline
    assert np.all(rec['age'] == 0)
    assert 1 <= int(rec['max_command_age']) <= tolerated
