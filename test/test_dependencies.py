"""Dependencies as users install them: every run-time import declared, the optional ones lazy."""

import ast
from pathlib import Path
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest

ROOT = Path(__file__).resolve().parent.parent

#: the import name -> the rosdep key that installs it (rosdistro's rosdep/*.yaml, or the
#: ROS package of the same name)
KEYS = {
    'numpy': 'python3-numpy', 'scipy': 'python3-scipy', 'yaml': 'python3-yaml',
    'matplotlib': 'python3-matplotlib', 'serial': 'python3-serial',
    'rosbags': 'python3-rosbags-pip', 'control': 'python-control-pip',
    # rosbags' own dependencies (the bag compression codecs it brings)
    'lz4': 'python3-rosbags-pip', 'backports': 'python3-rosbags-pip',
    'compression': 'python3-rosbags-pip',
}
ROS_PACKAGES = {'rclpy', 'ament_index_python', 'rcl_interfaces', 'builtin_interfaces',
                'sensor_msgs', 'geometry_msgs', 'std_msgs', 'std_srvs', 'rosgraph_msgs',
                'diagnostic_msgs', 'domain_coordinator', 'visualization_msgs'}
#: optional, without a rosdep key: imported only inside the functions that need them
OPTIONAL = {'distributed'}


def _imports():
    """(module, top-level name, at module level?) of every import in the package."""
    out = []
    for path in sorted((ROOT / 'flexarm_core').rglob('*.py')) + \
            sorted((ROOT / 'flexarm_ros').rglob('*.py')):
        tree = ast.parse(path.read_text())
        top = {id(n) for n in tree.body}
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            else:
                continue
            for n in names:
                out.append((path.relative_to(ROOT), n.split('.')[0], id(node) in top))
    return out


def _exec_depends():
    root = ET.parse(ROOT / 'package.xml').getroot()
    return {e.text.strip() for e in root.findall('exec_depend')}


def test_every_third_party_module_imported_at_run_time_is_an_exec_depend_of_package_xml():
    deps = _exec_depends()
    std = set(sys.stdlib_module_names)
    missing = {}
    for path, name, _top in _imports():
        if name in std or name in ('flexarm_core', 'flexarm_ros') or name in OPTIONAL:
            continue
        key = KEYS.get(name, name if name in ROS_PACKAGES else None)
        assert key is not None, f'{path} imports {name}: no rosdep key known for it'
        if key not in deps:
            missing.setdefault(key, str(path))
    assert not missing, f'not declared in package.xml (exec_depend): {missing}'


def test_the_run_time_requirements_of_setup_py_cover_the_pip_installed_imports():
    text = (ROOT / 'setup.py').read_text()
    for dist in ('numpy', 'scipy', 'PyYAML', 'matplotlib', 'control', 'rosbags', 'pyserial'):
        assert f"'{dist}" in text, dist
    # python-control is imported at run time (lqr, shaped controllers): not a test extra
    setup = ast.parse(text)
    call = next(n for n in ast.walk(setup) if isinstance(n, ast.Call) and
                getattr(n.func, 'id', '') == 'setup')
    kw = {k.arg: k.value for k in call.keywords}
    required = [ast.literal_eval(e) for e in kw['install_requires'].elts]
    assert any(r.startswith('control') for r in required)


def test_optional_modules_are_imported_only_inside_the_functions_that_need_them():
    at_top = [(str(p), n) for p, n, top in _imports() if n in OPTIONAL and top]
    assert not at_top


@pytest.mark.parametrize('module', sorted({target.split(':')[0] for target in [
    'flexarm_ros.nodes.plant_sim', 'flexarm_ros.nodes.hardware_bridge',
    'flexarm_ros.nodes.strain_torque_estimator', 'flexarm_ros.nodes.payload_estimator',
    'flexarm_ros.nodes.trajectory_server', 'flexarm_ros.nodes.controller',
    'flexarm_ros.nodes.recorder', 'flexarm_ros.cli']}))
def test_each_executable_imports_with_the_optional_extras_blocked(module):
    code = ('import sys\n'
            "for name in ('distributed', 'dask'):\n"
            '    sys.modules[name] = None       # blocked: an import raises ImportError\n'
            f'import {module}\n')
    if module == 'flexarm_ros.cli':
        code += 'flexarm_ros.cli._all_parsers()\n'
    done = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=120, cwd=ROOT)
    assert done.returncode == 0, done.stderr


def test_a_scheduler_without_dask_distributed_is_refused_naming_the_extra(tmp_path):
    # (--out a .csv in an existing directory: the table path is checked first)
    code = ('import sys\n'
            "sys.modules['distributed'] = None\n"
            'from flexarm_ros.cli import main\n'
            "sys.exit(main(['sweep', 'robust_carbon', '--grid', 'controller.mu=0.5', "
            "'--payloads', '0.06082', '--scheduler', 'tcp://127.0.0.1:1', '--out', "
            f"{str(tmp_path / 'sweep.csv')!r}]))\n")
    done = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=120, cwd=ROOT)
    assert done.returncode == 2, done.stderr
    assert 'dask.distributed' in done.stderr and 'sweep' in done.stderr
    assert 'Traceback' not in done.stderr
